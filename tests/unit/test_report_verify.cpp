// The report schema round trip and rrcf verify, on random cases: every report
// written reads back as the explanation it came from, verify finds each of its
// claims true, and names the claim a report edited to lie makes.
#include <catch2/catch.hpp>

#include <algorithm>
#include <fstream>
#include <iterator>
#include <random>

#include "random_case.hpp"
#include "random_validity.hpp"
#include "rrcf/report.hpp"
#include "rrcf/report_reader.hpp"
#include "rrcf/verify.hpp"

using namespace rrcf;
using namespace rrcf::test;

namespace {

Spec spec_of(const Case& c, const Validity& validity) {
    Spec spec;
    spec.name = "random";
    spec.space = c.space;
    spec.actions = {"A", "B", "C", "D", "E"};
    spec.validity = validity;
    return spec;
}

SearchOptions random_options(std::mt19937_64& rng, const Space& space) {
    auto pick = [&](int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); };
    SearchOptions o;
    o.mode = static_cast<Mode>(pick(0, 2));
    if (o.mode == Mode::radius || pick(0, 4) == 0) o.max_distance = static_cast<Distance>(pick(0, 6));
    if (pick(0, 4) == 0) o.max_expanded = static_cast<std::uint64_t>(pick(1, static_cast<int>(space.size)));
    if (pick(0, 6) == 0) o.max_policy_queries = static_cast<std::uint64_t>(pick(1, static_cast<int>(space.size)));
    if (pick(0, 6) == 0) o.max_depth = static_cast<std::uint64_t>(pick(0, 4));
    if (pick(0, 2) == 0) o.cf_search = CfSearch::ball;
    if (pick(0, 2) == 0) o.targets = {0, 1, 2, 3, 4};
    o.batch_size = static_cast<std::size_t>(pick(1, 64));
    return o;
}

struct Written {
    Case c;
    Spec spec;
    Explanation ex;
    std::string json;
    std::vector<PolicySetting> settings;
};

Written write_random(std::mt19937_64& rng, bool constrained) {
    Case c;
    RandomValidity v;
    if (!constrained || !constrained_case(rng, c, v)) c = random_case(rng), v = {};
    Written w;
    w.c = c;
    w.spec = spec_of(c, v.validity);
    const auto filter = make_state_filter(w.spec.space, w.spec.validity);
    SearchOptions o = random_options(rng, c.space);
    o.validity = filter.get();
    FunctionPolicy policy([&](StateIndex s) { return c.actions[s]; });
    w.ex = explain(w.spec.space, policy, c.seed, o);
    const PolicyFile file{"random.csv", "csv", std::string(64, '0')};
    // Every other report carries policy settings, as a network's or a program's would.
    std::vector<PolicySetting> settings;
    if (w.ex.seed % 2 == 0)
        settings = {{"encoding", "factors", SettingSource::flag}, {"scale", "[1, 1]", SettingSource::defaulted}};
    w.settings = settings;
    w.json = json_report({w.spec, file, o, w.ex, RegionOutput::list, {}, settings});
    return w;
}

VerifyResult verify_against(const Case& c, const Spec& spec, const StoredReport& r) {
    FunctionPolicy policy([&](StateIndex s) { return c.actions[s]; });
    return verify_report(spec, policy, r);
}

}  // namespace

TEST_CASE("a report reads back as the explanation it was written from, and verify finds its claims true",
          "[report][verify][crosscheck]") {
    std::mt19937_64 rng(4242);
    int verified = 0;
    for (int iteration = 0; iteration < 600; ++iteration) {
        INFO("iteration " << iteration);
        const Written w = write_random(rng, iteration % 2 == 1);
        const StoredReport r = read_report(w.json, w.spec, "r.json");
        const Explanation& ex = w.ex;
        REQUIRE(r.seed == ex.seed);
        REQUIRE(r.seed_action == ex.seed_action);
        REQUIRE(r.mode == ex.mode);
        REQUIRE(r.policy_settings.size() == w.settings.size());
        for (std::size_t i = 0; i < w.settings.size(); ++i) {
            REQUIRE(r.policy_settings[i].key == w.settings[i].key);
            REQUIRE(r.policy_settings[i].value == w.settings[i].value);
            REQUIRE(r.policy_settings[i].source == w.settings[i].source);
        }
        REQUIRE(r.region);
        REQUIRE(*r.region == ex.region.to_vector());
        REQUIRE(r.region_size == ex.region.size());
        REQUIRE(states_of(r.minimal) == states_of(ex.minimal));
        REQUIRE(r.boundary);
        REQUIRE(states_of(*r.boundary) == states_of(ex.boundary));
        REQUIRE(r.boundary_size == ex.boundary_size);
        REQUIRE(r.rho == ex.rho);
        REQUIRE(r.status == ex.status);
        REQUIRE(r.stopped == ex.stopped);
        REQUIRE(r.metric_minimal == ex.metric_minimal);
        REQUIRE(r.nearest_invalid == ex.nearest_invalid);
        REQUIRE(r.complete.region == ex.complete.region);
        REQUIRE(r.complete.boundary == ex.complete.boundary);
        REQUIRE(r.complete.radius == ex.complete.radius);
        REQUIRE(r.complete.tied_minima == ex.complete.tied_minima);
        REQUIRE(r.targets.size() == ex.targets.size());
        for (std::size_t t = 0; t < r.targets.size(); ++t) {
            REQUIRE(r.targets[t].status == ex.targets[t].status);
            REQUIRE(r.targets[t].distance == ex.targets[t].distance);
            REQUIRE(states_of(r.targets[t].states) == states_of(ex.targets[t].states));
        }
        const VerifyResult result = verify_against(w.c, w.spec, r);
        INFO("false claim: " << result.false_claim);
        REQUIRE(result.holds);
        if (result.unchecked.empty()) ++verified;
    }
    CHECK(verified > 500);
}

TEST_CASE("verify names the claim a report edited to lie makes", "[verify]") {
    // x in 0..5, y in 0..3: action A where x + y < 4, B beyond, C at (5, 3); the seed (1, 1).
    const Space space = make_space({numeric("x", 0, 5), numeric("y", 0, 3)}, Metric::hybrid);
    const Case c{space, {}, state_index(space, std::vector<std::uint64_t>{1, 1})};
    Case k = c;
    for (StateIndex s = 0; s < space.size; ++s)
        k.actions.push_back(position(space, s, 0) + position(space, s, 1) >= 4 ? (s == space.size - 1 ? 2 : 1) : 0);
    const Spec spec = spec_of(k, {});
    FunctionPolicy policy([&](StateIndex s) { return k.actions[s]; });
    SearchOptions o;
    o.targets = {2};
    const Explanation ex = explain(space, policy, k.seed, o);
    const std::string json = json_report({spec, PolicyFile{"p.csv", "csv", ""}, o, ex, RegionOutput::list, {}, {}});
    const StoredReport truth = read_report(json, spec, "r.json");
    REQUIRE(verify_against(k, spec, truth).holds);
    REQUIRE(truth.minimal.size() == 3);  // (1, 3), (2, 2) and (3, 1), tied at rho = 2
    auto lie = [&](auto&& edit) {
        StoredReport r = truth;
        edit(r);
        const VerifyResult result = verify_against(k, spec, r);
        CHECK_FALSE(result.holds);
        return result.false_claim;
    };
    CHECK_THAT(lie([](StoredReport& r) {  // a region state removed: its neighbour in the region is not closed off
                   r.region->pop_back();  // (3, 0)
                   --r.region_size;
               }),
               Catch::StartsWith("complete.region:"));
    CHECK_THAT(lie([&](StoredReport& r) {  // a boundary state added to the region
                   r.region->push_back(r.boundary->front().state);
                   ++r.region_size;
               }),
               Catch::StartsWith("region:") && Catch::Contains("takes B, not A"));
    CHECK_THAT(lie([](StoredReport& r) {  // a boundary state's action changed
                   StoredCounterfactual& b = r.boundary->front();
                   b.action = b.labelled = 2;
               }),
               Catch::StartsWith("boundary") && Catch::Contains("takes B, not C"));
    CHECK_THAT(lie([](StoredReport& r) {  // rho lowered, with the minimal states moved to it
                   *r.rho -= 1;
                   for (auto& m : r.minimal) m.distance -= 1;
               }),
               Catch::Contains("distance"));
    CHECK_THAT(lie([](StoredReport& r) {  // a tie dropped, and the count with it
                   r.minimal.pop_back();
                   --r.minimal_count;
               }),
               Catch::StartsWith("tied_minima:") && Catch::Contains("is not listed"));
    CHECK_THAT(lie([](StoredReport& r) { ++r.minimal_count; }),  // a list said to be cut short, the count wrong
               Catch::StartsWith("tied_minima:") && Catch::Contains("the report counts 4"));
    {  // a list cut short with the right count holds: the listed states are among the ties
        StoredReport r = truth;
        r.minimal.pop_back();
        CHECK(verify_against(k, spec, r).holds);
    }
    CHECK_THAT(lie([](StoredReport& r) {  // the target's nearest state dropped
                   r.targets[0].states.clear();
                   r.targets[0].count = 0;
               }),
               Catch::StartsWith("target C:") && Catch::Contains("is not listed"));
    CHECK_THAT(lie([](StoredReport& r) { r.seed_action = r.seed_labelled = 1; }), Catch::StartsWith("seed"));
}

TEST_CASE("the region mask is the region, byte for byte, from a sparse list or from dense bit words",
          "[report]") {
    // Past two of the writer's 1 MiB chunks and not a multiple of 64, so every edge is met.
    const StateIndex n = 2 * (StateIndex{1} << 20) + 37;
    const Space space = make_space({numeric("a", 0, static_cast<std::int64_t>(n) - 1)}, Metric::hybrid);
    std::mt19937_64 random(7);
    for (const StateIndex count : {StateIndex{0}, StateIndex{3}, StateIndex{5000}, StateIndex{200000}, n}) {
        std::vector<StateIndex> states;
        if (count == n)
            for (StateIndex s = 0; s < n; ++s) states.push_back(s);
        else
            for (StateIndex i = 0; i < count; ++i) states.push_back(random() % n);
        states.push_back(n - 1);  // the last state, in the short last chunk
        std::sort(states.begin(), states.end());
        states.erase(std::unique(states.begin(), states.end()), states.end());
        StateSet region(n);
        region.insert_all(states);
        region.finish();
        CHECK(region.dense() == (states.size() > n / 64 + 1024));
        const std::string path = temp_dir() + "/m.npy";
        region_mask_output(path, space, region, true).commit();
        std::ifstream in(path, std::ios::binary);
        const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        const std::size_t body = bytes.size() - static_cast<std::size_t>(n);
        REQUIRE(bytes.size() > n);
        std::string expected(static_cast<std::size_t>(n), '\0');
        for (const StateIndex s : states) expected[static_cast<std::size_t>(s)] = 1;
        CHECK(bytes.substr(body) == expected);
    }
}
