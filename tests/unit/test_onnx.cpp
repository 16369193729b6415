#include <catch2/catch.hpp>

#include <filesystem>
#include <thread>

#include "helpers.hpp"
#include "rrcf/cached_policy.hpp"
#include "rrcf/check.hpp"
#include "rrcf/error.hpp"
#include "rrcf/policy_file.hpp"
#include "rrcf/search.hpp"
#include "rrcf/state.hpp"
#include "same_explanation.hpp"

using namespace rrcf;
using namespace rrcf::test;

namespace {

const std::string kFixtures = std::string(RRCF_SOURCE_DIR) + "/tests/fixtures/onnx/";

std::vector<ActionId> actions_of(Policy& policy, StateIndex size) {
    std::vector<StateIndex> states(size);
    for (StateIndex s = 0; s < size; ++s) states[s] = s;
    std::vector<ActionId> actions(size);
    policy.act(states, actions);
    return actions;
}

std::vector<ActionId> table(const Spec& spec, const std::string& path, PolicyOptions options = {}) {
    const auto policy = load_policy(spec, identify_policy_file(path), options);
    return actions_of(*policy, spec.space.size);
}

std::string onnx_error(const std::string& spec, const std::string& model, PolicyOptions options = {}) {
    try {
        table(load_spec(kFixtures + spec), model, options);
    } catch (const Error& e) {
        return e.one_line();
    }
    return "no error";
}

}  // namespace

TEST_CASE("each encoding gives the actions computed independently by the fixture script", "[onnx]") {
    for (const std::string encoding : {"one_hot_index", "factors", "one_hot_factors", "template", "value"}) {
        INFO(encoding);
        const Spec spec = load_spec(kFixtures + encoding + ".yaml");
        const auto expected = table(spec, kFixtures + encoding + ".expected.csv");
        for (std::size_t batch : {1, 7, 4096})
            for (Materialize m : {Materialize::automatic, Materialize::always, Materialize::never}) {
                PolicyOptions o;
                o.batch_size = batch;
                o.materialize = m;
                CHECK(table(spec, kFixtures + encoding + ".onnx", o) == expected);
            }
    }
}

TEST_CASE("encodings write the documented vectors", "[onnx]") {
    const Spec spec = load_spec(kFixtures + "template.yaml");
    const Observation obs = resolve(spec.observation, spec.space);
    REQUIRE(observation_size(obs, spec.space) == 6);
    std::vector<float> row(6);
    encode(obs, spec.space, parse_state(spec.space, "2,b,3", "s"), row.data());
    // a = 2 -> 2*0.5+1 at slot 1; c = b (position 2) at slot 4; h = 3 -> 3*2-1 at slot 5
    CHECK(row == std::vector<float>{0.25f, 2.0f, 0.7f, -0.3f, 2.0f, 5.0f});
    ObservationConfig c;
    c.encoding = Encoding::one_hot_factors;
    const Observation ohf = resolve(c, spec.space);
    std::vector<float> hot(observation_size(ohf, spec.space));
    encode(ohf, spec.space, parse_state(spec.space, "0,g,3", "s"), hot.data());
    CHECK(hot == std::vector<float>{0, 1, 0, 0, 0, 1, 0, 0, 0, 0, 1});
}

TEST_CASE("the side-car overrides the spec and flags override both", "[onnx]") {
    const std::string dir = temp_dir();
    std::filesystem::copy_file(kFixtures + "factors.onnx", dir + "/m.onnx");
    // The spec says one_hot_index (48 inputs); the network takes the factors (3).
    const Spec spec = load_spec(kFixtures + "one_hot_index.yaml");
    CHECK_THROWS_WITH(table(spec, dir + "/m.onnx"),
                      Catch::Contains("takes 3 values per state, the one_hot_index encoding gives 48"));
    std::ofstream(dir + "/m.onnx.yaml") << "encoding: factors\nscale: {a: 0.5, h: 2.0}\noffset: {a: 1.0, h: -1.0}\n";
    CHECK(table(spec, dir + "/m.onnx") ==
          table(load_spec(kFixtures + "factors.yaml"), kFixtures + "factors.expected.csv"));
    PolicyOptions flags;
    flags.observation.encoding = Encoding::one_hot_factors;
    CHECK_THROWS_WITH(table(spec, dir + "/m.onnx", flags), Catch::Contains("one_hot_factors encoding gives 11"));
    flags = {};
    flags.observation.input = "nope";
    CHECK_THROWS_WITH(table(spec, dir + "/m.onnx", flags),
                      Catch::Contains("no input named 'nope'") && Catch::Contains("inputs: obs"));
    std::ofstream(dir + "/m.onnx.yaml") << "encoding: pictures\n";
    CHECK_THROWS_WITH(table(spec, dir + "/m.onnx"), Catch::Contains("m.onnx.yaml:1: unknown encoding 'pictures'"));
}

TEST_CASE("network errors are clear", "[onnx]") {
    CHECK_THAT(onnx_error("failing.yaml", kFixtures + "nan.onnx"),
               Catch::Contains("is NaN") && Catch::Contains("state (a=-1,c=r,h=0)"));
    CHECK_THAT(onnx_error("failing.yaml", kFixtures + "wide_free.onnx"),
               Catch::Contains("outside the 4 declared actions"));
    CHECK_THAT(onnx_error("failing.yaml", kFixtures + "wide.onnx"),
               Catch::Contains("has 6 values per state, the spec declares 4 actions"));
    CHECK_THAT(onnx_error("failing.yaml", kFixtures + "unsupported.onnx"),
               Catch::Contains("does not support operator com.example.FrobnicateOp (node onnx_node!frob)"));
    CHECK_THAT(onnx_error("failing.yaml", kFixtures + "threed.onnx"), Catch::Contains("has shape [N,2,2]"));
    CHECK_THAT(onnx_error("factors.yaml", kFixtures + "one_hot_index.onnx"),
               Catch::Contains("input 'obs' takes 48 values per state, the factors encoding gives 3"));
    CHECK_THAT(onnx_error("factors.yaml", write_temp("e.onnx", "")), Catch::Contains("the ONNX file is empty"));
    std::ifstream in(kFixtures + "factors.onnx", std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    CHECK_THAT(onnx_error("factors.yaml", write_temp("t.onnx", bytes.substr(0, bytes.size() / 2))),
               Catch::Contains("not an ONNX model"));
    CHECK_THAT(onnx_error("factors.yaml", write_temp("x.onnx", "name: not a network\n")),
               Catch::Contains("not an ONNX model"));
    CHECK_THAT(onnx_error("factors.yaml", "/nonexistent/m.onnx"), Catch::Contains("no such file"));
    PolicyOptions value;
    value.observation.action_from = ActionFrom::value;
    CHECK_THAT(onnx_error("factors.yaml", kFixtures + "factors.onnx", value),
               Catch::Contains("action_from: value needs an output of shape [N] or [N,1]"));
    const Spec failing = load_spec(kFixtures + "failing.yaml");
    CHECK_THROWS_WITH(check_policy(failing, identify_policy_file(kFixtures + "wide.onnx"), {}),
                      Catch::Contains("has 6 values per state, the spec declares 4 actions"));
}

TEST_CASE("the cache asks the network once per state", "[onnx]") {
    std::uint64_t inner_calls = 0;
    auto inner = std::make_unique<FunctionPolicy>([&](StateIndex s) {
        ++inner_calls;
        return static_cast<ActionId>(s % 3);
    });
    CachedPolicy cache(std::move(inner), 100);
    const std::vector<StateIndex> states{5, 7, 5, 9, 7};
    std::vector<ActionId> actions(states.size());
    cache.act(states, actions);
    CHECK(actions == std::vector<ActionId>{2, 1, 2, 0, 1});
    CHECK(inner_calls == 3);
    cache.act(states, actions);
    CHECK(inner_calls == 3);
    cache.fill_all(16);
    CHECK(inner_calls == 100);
    CHECK(cache.inner_queries() == 100);

    // Through the search on a real network: one inference per distinct state opened.
    const Spec taxi = taxi_spec();
    PolicyOptions never;
    never.materialize = Materialize::never;
    const auto policy =
        load_policy(taxi, identify_policy_file(std::string(RRCF_SOURCE_DIR) + "/policies/taxi-v3/mlp-50.onnx"), never);
    const Explanation ex = explain(taxi.space, *policy, parse_state(taxi.space, "1,1,1,2", "s"), {});
    CHECK(dynamic_cast<CachedPolicy&>(*policy).inner_queries() == ex.stats.opened);
    CHECK(ex.stats.policy_queries == ex.stats.opened);
}

TEST_CASE("materializing with several jobs asks the same batches and fails as with one", "[onnx]") {
    // Invalid: every state divisible by 7. Failing (when asked to): 302, slowly,
    // and every state from `fails_from` on (run(_, 305): the next batch too).
    // With several jobs, 302 fails only once a later batch has failed (a wait on
    // that event, not a sleep), so the later failure always comes first in time;
    // later_first counts the runs where it did.
    std::atomic<int> later_first{0};
    const auto run = [&later_first](unsigned jobs, std::optional<StateIndex> fails_from) {
        auto later_failed = std::make_shared<std::atomic<bool>>(false);
        auto inner = std::make_unique<FunctionPolicy>([=, &later_first](StateIndex s) {
            if (fails_from && s == 302) {
                const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
                while (jobs > 1 && !*later_failed && std::chrono::steady_clock::now() < until)
                    std::this_thread::sleep_for(std::chrono::microseconds(100));  // polls the event
                later_first += jobs > 1 && *later_failed;
                throw Error("net.onnx", "no answer for state " + std::to_string(s));
            }
            if (fails_from && s >= *fails_from) {
                *later_failed = true;
                throw Error("net.onnx", "no answer for state " + std::to_string(s));
            }
            return static_cast<ActionId>(s % 3);
        });
        FunctionPolicy& counted = *inner;
        CachedPolicy cache(std::move(inner), 1000);
        struct NoSevens final : StateFilter {
            bool valid(StateIndex s) const override { return s % 7 != 0; }
        } sevens;
        std::vector<std::uint64_t> told;
        std::string failure;
        try {
            cache.fill_all(
                13, &sevens, [&](std::uint64_t done, std::uint64_t) { told.push_back(done); }, jobs);
        } catch (const Error& e) {
            failure = e.what();
        }
        std::vector<ActionId> answers;
        if (failure.empty()) {
            CHECK(counted.calls == cache.inner_queries());
            std::vector<StateIndex> valid;
            for (StateIndex s = 0; s < 1000; ++s)
                if (s % 7) valid.push_back(s);
            answers.resize(valid.size());
            cache.act(valid, answers);
            CHECK(counted.calls == valid.size());  // nothing asked again
        }
        return std::tuple(answers, told, failure);
    };
    const auto [one, told_one, no_failure] = run(1, std::nullopt);
    CHECK(no_failure.empty());
    CHECK(told_one.back() == 1000);
    CHECK(std::is_sorted(told_one.begin(), told_one.end()));
    for (unsigned jobs : {2u, 4u}) {
        const auto [answers, told, failure] = run(jobs, std::nullopt);
        CHECK(failure.empty());
        CHECK(answers == one);
        CHECK(told == told_one);  // the same batches, told in order
    }
    // The first failing batch in index order wins, whichever thread failed first.
    const std::string first_failure = std::get<2>(run(1, 305));
    CHECK_THAT(first_failure, Catch::Contains("state 302"));
    for (int repeat = 0; repeat < 5; ++repeat) CHECK(std::get<2>(run(4, 305)) == first_failure);
    CHECK(later_first == 5);  // each run with 4 jobs took the path where the later batch failed first
}

TEST_CASE("a network materialized with two jobs gives every state's action as with one", "[onnx]") {
    const Spec taxi = taxi_spec();
    const PolicyFile net = identify_policy_file(std::string(RRCF_SOURCE_DIR) + "/policies/taxi-v3/mlp-50.onnx");
    PolicyOptions o;
    o.materialize = Materialize::always;
    o.batch_size = 16;  // 32 batches: several in flight at once
    const auto one = load_policy(taxi, net, o);
    o.jobs = 2;
    const auto two = load_policy(taxi, net, o);
    CHECK(all_actions(taxi, *two) == all_actions(taxi, *one));
    CHECK(two->counters().evaluations == std::optional<std::uint64_t>(500));
    CHECK(two->answers_from_memory());
}

namespace {

// Counts how often each state was asked and how many calls run at once.
class CountingPolicy final : public Policy {
public:
    CountingPolicy(std::size_t states, bool concurrent, std::optional<StateIndex> fails)
        : asked_(states), concurrent_(concurrent), fails_(fails) {}
    void act(std::span<const StateIndex> states, std::span<ActionId> actions) override {
        const int now = ++running_;
        ++entered_;
        int seen = most_at_once_.load();
        while (now > seen && !most_at_once_.compare_exchange_weak(seen, now)) {}
        // The first call waits for a second to begin (at most 2 s; 0.3 s where
        // calls are to be serialized): where the cache lets calls overlap one
        // then does, whatever the scheduler does; where it serializes them none
        // begins, and the wait runs out once.
        if (meet_ && !first_called_.exchange(true)) {
            const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(concurrent_ ? 2000 : 300);
            while (entered_ < 2 && std::chrono::steady_clock::now() < until)
                std::this_thread::sleep_for(std::chrono::microseconds(100));  // polls the event
        }
        for (std::size_t i = 0; i < states.size(); ++i) {
            ++asked_[states[i]];
            if (fails_ && states[i] == *fails_) {
                --running_;
                throw Error("net.onnx", "no answer for state " + std::to_string(states[i]));
            }
            actions[i] = static_cast<ActionId>(states[i] % 5);
        }
        --running_;
    }
    bool answers_concurrently() const override { return concurrent_; }
    std::vector<std::atomic<int>> asked_;
    std::atomic<int> running_{0}, most_at_once_{0};
    std::atomic<bool> first_called_{false};
    std::atomic<int> entered_{0};  // calls begun: a second one begun while the first waits overlaps it
    bool meet_ = false;            // the first call waits for a second (the test of overlapping calls)

private:
    bool concurrent_;
    std::optional<StateIndex> fails_;
};

}  // namespace

TEST_CASE("threads sharing the cache ask each state once, at once only where the network allows", "[onnx]") {
    for (const bool concurrent : {false, true}) {
        for (const StateIndex size : {StateIndex{2000}, (StateIndex{1} << 28) + 1}) {  // dense and hashed answers
            auto inner = std::make_unique<CountingPolicy>(2000, concurrent, std::nullopt);
            CountingPolicy& counted = *inner;
            counted.meet_ = true;
            CachedPolicy cache(std::move(inner), size);
            std::vector<std::thread> threads;
            std::atomic<int> wrong{0};
            for (int t = 0; t < 4; ++t)
                threads.emplace_back([&, t] {
                    for (int round = 0; round < 40; ++round) {  // overlapping windows, repeats inside a call
                        std::vector<StateIndex> states;
                        for (int k = 0; k < 64; ++k) states.push_back((round * 37 + t * 11 + k * 3) % 2000);
                        states.push_back(states.front());
                        std::vector<ActionId> actions(states.size());
                        cache.act(states, actions);
                        for (std::size_t i = 0; i < states.size(); ++i) wrong += actions[i] != ActionId(states[i] % 5);
                    }
                });
            for (auto& th : threads) th.join();
            CHECK(wrong == 0);
            std::uint64_t distinct = 0;
            for (auto& n : counted.asked_) {
                CHECK(n.load() <= 1);
                distinct += n.load();
            }
            CHECK(cache.inner_queries() == distinct);
            if (concurrent)
                CHECK(counted.most_at_once_ > 1);
            else
                CHECK(counted.most_at_once_ == 1);
        }
    }
}

TEST_CASE("a failing state fails every call that needs it, and nothing is half-stored", "[onnx]") {
    auto inner = std::make_unique<CountingPolicy>(100, true, StateIndex{42});
    CachedPolicy cache(std::move(inner), 100);
    std::atomic<int> failures{0};
    std::vector<std::thread> threads;
    for (int t = 0; t < 3; ++t)
        threads.emplace_back([&] {
            std::vector<StateIndex> states{40, 41, 42, 43};
            std::vector<ActionId> actions(states.size());
            try {
                cache.act(states, actions);
            } catch (const Error& e) {
                failures += std::string(e.what()).find("state 42") != std::string::npos;
            }
        });
    for (auto& th : threads) th.join();
    CHECK(failures == 3);
    CHECK(cache.inner_queries() == 0);  // a failed call stores nothing
    std::vector<StateIndex> fine{40, 41};
    std::vector<ActionId> actions(2);
    cache.act(fine, actions);
    CHECK(actions == std::vector<ActionId>{0, 1});
}

TEST_CASE("a network searched with two jobs gives the one-job explanation and asks each state once", "[onnx]") {
    const Spec taxi = taxi_spec();
    const PolicyFile net = identify_policy_file(std::string(RRCF_SOURCE_DIR) + "/policies/taxi-v3/mlp-50.onnx");
    PolicyOptions never;
    never.materialize = Materialize::never;
    never.batch_size = 8;  // layers of many batches: opened in parallel
    for (const char* seed : {"1,1,1,2", "0,1,2,1", "4,4,InTaxi,0"}) {
        SearchOptions one;
        one.batch_size = never.batch_size;
        SearchOptions two = one;
        two.jobs = 2;
        const auto p1 = load_policy(taxi, net, never), p2 = load_policy(taxi, net, never);
        const StateIndex s = parse_state(taxi.space, seed, "s");
        const Explanation a = explain(taxi.space, *p1, s, one), b = explain(taxi.space, *p2, s, two);
        require_same(a, b);
        CHECK(p2->counters().evaluations == std::optional<std::uint64_t>(b.stats.opened));
    }
}

TEST_CASE("the shipped networks: mlp-100 imitates the optimal table exactly, mlp-50 only partly", "[onnx]") {
    const Spec taxi = taxi_spec();
    const std::string dir = std::string(RRCF_SOURCE_DIR) + "/policies/taxi-v3/";
    const auto optimal = table(taxi, dir + "optimal.csv");
    CHECK(table(taxi, dir + "mlp-100.onnx") == optimal);
    const auto half = table(taxi, dir + "mlp-50.onnx");
    std::size_t same = 0;
    for (std::size_t s = 0; s < half.size(); ++s) same += half[s] == optimal[s];
    CHECK(same > 300);
    CHECK(same < 500);
}
