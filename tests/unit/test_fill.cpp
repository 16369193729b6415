// The fill engine (exact mode as a bitset flood fill) against the definitions
// and against the bucket queue, on random spaces small (inside a word) and large
// (strides past a word and past a parallel chunk), with and without constraints.
#include <catch2/catch.hpp>

#include "helpers.hpp"
#include "oracle.hpp"
#include "random_case.hpp"
#include "core/region_fill.hpp"
#include "random_validity.hpp"
#include "rrcf/search.hpp"
#include "rrcf/validity.hpp"
#include "same_explanation.hpp"

using namespace rrcf;
using namespace rrcf::test;

namespace {

// A table policy as the CLI's tables are: answers from memory, counted; with
// `words`, also 64 states at a time (Policy::action_word), as dense tables do.
class TablePolicy final : public Policy {
public:
    explicit TablePolicy(const std::vector<ActionId>& actions, bool words = false)
        : actions_(actions), asked_(actions.size()), words_(words) {}
    bool action_word(std::uint64_t word, ActionId action, std::uint64_t& mask) override {
        if (!words_) return false;
        mask = 0;
        for (std::uint64_t s = word * 64; s < std::min<std::uint64_t>(actions_.size(), word * 64 + 64); ++s)
            mask |= std::uint64_t{actions_[s] == action} << (s & 63);
        ++words_asked_;
        return true;
    }
    std::uint64_t words_asked() const { return words_asked_; }
    void act(std::span<const StateIndex> states, std::span<ActionId> actions) override {
        for (std::size_t i = 0; i < states.size(); ++i) {
            actions[i] = actions_[states[i]];
            asked_[states[i]].fetch_add(1);
        }
    }
    bool answers_from_memory() const override { return true; }
    std::uint64_t asked_twice() const {
        return static_cast<std::uint64_t>(std::count_if(asked_.begin(), asked_.end(), [](auto& n) { return n > 1; }));
    }

private:
    const std::vector<ActionId>& actions_;
    std::vector<std::atomic<int>> asked_;
    bool words_;
    std::atomic<std::uint64_t> words_asked_{0};
};

// Up to 2^16 states in 2 to 5 factors of up to 60 values: strides of many words,
// and with two threads several chunks (of 2^12 states at least).
Case large_case(std::mt19937_64& rng) {
    return sized_case(rng, {.min_factors = 2, .max_factors = 5, .max_states = 1 << 16, .max_values = 60,
                            .min_actions = 2, .min_centres = 2});
}

// asked_again: the states the fill may ask twice (the ties it drops and finds again).
Factor factor(int j, FactorKind kind, std::uint64_t size) {
    Factor f;
    f.name = "f" + std::to_string(j);
    f.kind = kind;
    f.size = size;
    return f;
}

Explanation run(const Case& c, SearchOptions o, Engine engine, unsigned jobs, const StateFilter* validity = nullptr,
                std::optional<std::uint64_t> asked_again = 0, bool words = false) {
    o.engine = engine;
    o.jobs = jobs;
    o.validity = validity;
    TablePolicy policy(c.actions, words);
    Explanation ex = explain(c.space, policy, c.seed, o);
    // Words: the fill takes them without constraints (a constraint is asked per state).
    if (words && (engine != Engine::fill || validity)) REQUIRE(policy.words_asked() == 0);
    if (words && engine == Engine::fill && !validity && ex.stats.opened > 1) REQUIRE(policy.words_asked() > 0);
    if (asked_again && !words) REQUIRE(policy.asked_twice() == *asked_again);  // each state once, whatever the threads
    REQUIRE(ex.stats.policy_queries == ex.stats.opened);             // distinct states
    return ex;
}

// The fill, with one and two threads, against the definitions and the queue;
// `asked_again` as for run() (nullopt where a lowered tie cap re-asks ties).
void check_case(const Case& c, const Oracle& o, const SearchOptions& opt, const StateFilter* validity,
                std::optional<std::uint64_t> asked_again = 0) {
    const Explanation queue = run(c, opt, Engine::queue, 1, validity);
    for (const auto& [jobs, words] : {std::pair{1u, false}, {2u, false}, {1u, true}, {2u, true}}) {
        INFO("jobs " << jobs << (words ? ", 64 states a word" : ""));
        const Explanation fill = run(c, opt, Engine::fill, jobs, validity, asked_again, words);
        // By the definitions: the region, its boundary, and the nearest of the boundary.
        const auto R = o.region();
        const auto C = o.boundary(R);
        std::optional<Distance> rho;
        std::set<StateIndex> nearest;
        for (StateIndex s : C) {
            const Distance d = o.dist(c.seed, s);
            if (!rho || d < *rho) nearest.clear();
            if (!rho || d <= *rho) nearest.insert(s);
            rho = rho ? std::min(*rho, d) : d;
        }
        REQUIRE(states_of(fill.region) == R);
        if (fill.boundary_listed) REQUIRE(states_of(fill.boundary) == C);
        REQUIRE(fill.boundary_size == C.size());
        REQUIRE(fill.stats.visited == R.size() + C.size());
        REQUIRE(fill.rho == rho);
        REQUIRE(states_of(fill.minimal) == nearest);
        std::optional<Distance> invalid;  // the nearest invalid neighbour of the region
        for (StateIndex s : R)
            for (StateIndex t : o.neighbours(s))
                if (!o.ok(t)) invalid = invalid ? std::min(*invalid, o.dist(c.seed, t)) : o.dist(c.seed, t);
        REQUIRE(fill.nearest_invalid == invalid);
        require_same(fill, queue);
    }
}

SearchOptions random_options(std::mt19937_64& rng) {
    SearchOptions opt;
    switch (std::uniform_int_distribution<int>(0, 3)(rng)) {
        case 0: opt.boundary_limit = 0; break;  // --region-output summary
        case 1: opt.boundary_limit = std::uniform_int_distribution<std::uint64_t>(0, 40)(rng); break;
        default: break;
    }
    return opt;
}

}  // namespace

TEST_CASE("the fill equals the definitions and the queue on small random spaces", "[fill][crosscheck]") {
    std::mt19937_64 rng(20261214);
    for (int iteration = 0; iteration < 600; ++iteration) {
        const Case c = random_case(rng);
        INFO("iteration " << iteration << " space size " << c.space.size << " seed " << c.seed);
        check_case(c, Oracle{c.space, c.actions, c.seed}, random_options(rng), nullptr);
    }
}

TEST_CASE("the fill equals the definitions and the queue on large random spaces", "[fill][crosscheck]") {
    std::mt19937_64 rng(1214);
    for (int iteration = 0; iteration < 50; ++iteration) {
        const Case c = large_case(rng);
        INFO("iteration " << iteration << " space size " << c.space.size << " seed " << c.seed);
        check_case(c, Oracle{c.space, c.actions, c.seed}, random_options(rng), nullptr);
    }
}

TEST_CASE("the fill equals the definitions and the queue with constraints and forbid", "[fill][crosscheck]") {
    std::mt19937_64 rng(77);
    for (int iteration = 0; iteration < 400; ++iteration) {
        Case c;
        RandomValidity v;
        if (!constrained_case(rng, c, v)) continue;
        INFO("iteration " << iteration << " space size " << c.space.size << " seed " << c.seed);
        const auto filter = make_state_filter(c.space, v.validity);
        Oracle o{c.space, c.actions, c.seed, v.mask};
        check_case(c, o, random_options(rng), filter.get());
    }
}

TEST_CASE("more ties than a thread keeps are found again, all of them, and counted", "[fill]") {
    // Seed all zeros; the action is 0 while at most one factor is non-zero, so the
    // boundary is every state with two non-zero factors: 3 * 199^2 ties at distance 2.
    std::vector<Factor> fs;
    for (int j = 0; j < 3; ++j) fs.push_back(factor(j, FactorKind::categorical, 200));
    Case c;
    c.space = make_space(fs, Metric::hybrid);
    c.actions.resize(c.space.size);
    for (StateIndex s = 0; s < c.space.size; ++s) {
        int nonzero = 0;
        for (std::size_t j = 0; j < 3; ++j) nonzero += position(c.space, s, j) != 0;
        c.actions[s] = nonzero <= 1 ? 0 : 1;
    }
    const std::uint64_t ties = 3 * 199 * 199;
    const Explanation queue = run(c, {}, Engine::queue, 1);
    for (unsigned jobs : {1u, 2u}) {
        // One thread meets them all and asks them again; two may each meet fewer than they keep.
        const Explanation fill =
            run(c, {}, Engine::fill, jobs, nullptr, jobs == 1 ? std::optional(ties) : std::nullopt);
        REQUIRE(fill.minimal.size() == ties);
        REQUIRE(fill.rho == Distance{2});
        require_same(fill, queue);
    }
}

// The cap on the ties a thread keeps, lowered for one test and put back.
struct TiesKept {
    explicit TiesKept(std::size_t n) : before(fill_testing::ties_kept) { fill_testing::ties_kept = n; }
    ~TiesKept() { fill_testing::ties_kept = before; }
    std::size_t before;
};

TEST_CASE("ties past a lowered cap are found again exactly, with constraints and two threads", "[fill][crosscheck]") {
    // The path that needs 65,536 ties, reached on small spaces by lowering the
    // cap to 0..3; the counter shows it taken, not left to how threads overlap.
    std::mt19937_64 rng(36);
    const std::uint64_t before = fill_testing::ties_found_again.load();
    int constrained = 0;
    for (int iteration = 0; iteration < 300; ++iteration) {
        const TiesKept cap(static_cast<std::size_t>(iteration % 4));
        INFO("iteration " << iteration << " cap " << fill_testing::ties_kept);
        if (iteration % 2) {
            Case c;
            RandomValidity v;
            if (!constrained_case(rng, c, v)) continue;
            const auto filter = make_state_filter(c.space, v.validity);
            check_case(c, Oracle{c.space, c.actions, c.seed, v.mask}, random_options(rng), filter.get(),
                       std::nullopt);
            ++constrained;
        } else {
            const Case c = iteration % 6 ? random_case(rng) : large_case(rng);
            check_case(c, Oracle{c.space, c.actions, c.seed}, random_options(rng), nullptr, std::nullopt);
        }
    }
    CHECK(constrained > 50);
    CHECK(fill_testing::ties_found_again.load() - before > 100);  // 160 with this seed
}

TEST_CASE("an interrupted fill certifies nothing, with one thread or two", "[fill]") {
    // A space of 2^22 states with one region: both threads' sweeps look at the flag.
    std::vector<Factor> fs;
    for (int j = 0; j < 2; ++j) fs.push_back(factor(j, FactorKind::numeric, 2048));
    Case c;
    c.space = make_space(fs, Metric::hybrid);
    c.actions.assign(c.space.size, 0);
    c.actions.back() = 1;
    for (unsigned jobs : {1u, 2u}) {
        std::atomic<bool> interrupt{true};
        SearchOptions opt;
        opt.interrupt = &interrupt;
        const Explanation ex = run(c, opt, Engine::fill, jobs);
        REQUIRE(ex.stopped == StopReason::interrupted);
        REQUIRE(ex.region.size() < c.space.size - 1);  // it stopped early
        REQUIRE(!ex.rho);
        REQUIRE(ex.status == CounterfactualStatus::unknown);
        REQUIRE(!(ex.complete.region || ex.complete.boundary || ex.complete.radius || ex.complete.tied_minima));
    }
}

TEST_CASE("the fill only where it applies, and auto takes it for policies answering from memory", "[fill]") {
    std::mt19937_64 rng(9);
    const Case c = large_case(rng);
    for (auto set : std::vector<std::function<void(SearchOptions&)>>{
             [](SearchOptions& o) { o.mode = Mode::cutoff; }, [](SearchOptions& o) { o.max_distance = 3; },
             [](SearchOptions& o) { o.max_depth = 3; }, [](SearchOptions& o) { o.max_expanded = 10; },
             [](SearchOptions& o) { o.max_policy_queries = 10; }, [](SearchOptions& o) { o.time_limit_s = 9; },
             [](SearchOptions& o) { o.keep_continuation = true; }, [](SearchOptions& o) { o.max_memory = 1024; }}) {
        SearchOptions opt;
        set(opt);
        CHECK_THROWS_AS(run(c, opt, Engine::fill, 1), std::invalid_argument);
        CHECK_NOTHROW(run(c, opt, Engine::automatic, 1));
    }
    // The progress callback tells the engine: the fill has no distance order.
    auto engine_of = [&](Policy& policy) {
        std::optional<bool> by_distance;
        SearchOptions opt;
        opt.progress = [&](const SearchProgress& p) { by_distance = p.by_distance; };
        explain(c.space, policy, c.seed, opt);
        return by_distance;
    };
    TablePolicy table(c.actions);
    FunctionPolicy function([&](StateIndex s) { return c.actions[s]; });
    REQUIRE(engine_of(table) == false);
    REQUIRE(engine_of(function).value_or(true) == true);
}
