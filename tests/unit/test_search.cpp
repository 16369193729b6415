#include <catch2/catch.hpp>

#include "helpers.hpp"
#include "rrcf/policy_file.hpp"
#include "rrcf/search.hpp"
#include "rrcf/state.hpp"

using namespace rrcf;
using namespace rrcf::test;

namespace {
// A line 0..9 where the seed action (0) holds on [lo, hi].
Space line() { return make_space({numeric("x", 0, 9)}, Metric::hybrid); }
FunctionPolicy band(StateIndex lo, StateIndex hi) {
    return FunctionPolicy([=](StateIndex s) { return s >= lo && s <= hi ? 0 : 1; });
}
}  // namespace

TEST_CASE("exact: the region is the band, the boundary its two ends", "[search]") {
    const Space sp = line();
    auto policy = band(2, 6);
    const Explanation ex = explain(sp, policy, 3, {});
    CHECK(ex.region == std::vector<StateIndex>{2, 3, 4, 5, 6});
    REQUIRE(ex.boundary.size() == 2);
    CHECK(ex.boundary[0].state == 1);  // distance 2
    CHECK(ex.boundary[0].distance == 2);
    CHECK(ex.boundary[1].state == 7);  // distance 4
    CHECK(ex.rho == 2);
    REQUIRE(ex.minimal.size() == 1);
    CHECK(ex.minimal[0].state == 1);
    CHECK(ex.status == CounterfactualStatus::found);
    CHECK(ex.stats.visited == 7);
    CHECK(ex.stats.opened == 7);
    CHECK(ex.stats.policy_queries == 7);
}

TEST_CASE("cutoff settles only the ball of radius rho", "[search]") {
    const Space sp = line();
    auto policy = band(2, 8);
    SearchOptions opt;
    opt.mode = Mode::cutoff;
    const Explanation ex = explain(sp, policy, 3, opt);
    CHECK(ex.rho == 2);
    CHECK(ex.region == std::vector<StateIndex>{2, 3, 4, 5});
    REQUIRE(ex.minimal.size() == 1);
    CHECK(ex.minimal[0].state == 1);
    CHECK_FALSE(ex.complete.region);
    CHECK(ex.complete.radius);
    CHECK(ex.complete.tied_minima);
    CHECK(ex.stats.opened == 5);  // 3, 2, 4, 1, 5
    CHECK(ex.stopped == std::nullopt);
}

TEST_CASE("radius keeps inside the ball", "[search]") {
    const Space sp = line();
    auto policy = band(0, 8);
    SearchOptions opt;
    opt.mode = Mode::radius;
    opt.max_distance = 2;
    const Explanation ex = explain(sp, policy, 3, opt);
    CHECK(ex.region == std::vector<StateIndex>{1, 2, 3, 4, 5});
    CHECK(ex.boundary.empty());
    CHECK(ex.status == CounterfactualStatus::unknown);
    CHECK_FALSE(ex.rho);
    CHECK_FALSE(ex.complete.region);
    CHECK_FALSE(ex.stopped);  // the ball is the question, not a budget
    opt.max_distance = 5;
    const Explanation wide = explain(sp, policy, 3, opt);
    CHECK_FALSE(wide.rho);
    CHECK(wide.status == CounterfactualStatus::unknown);  // x=9 lies at distance 6
    opt.max_distance = 6;
    const Explanation wider = explain(sp, policy, 3, opt);
    CHECK(wider.status == CounterfactualStatus::found);
    CHECK(wider.rho == 6);
    SearchOptions no_ball;
    no_ball.mode = Mode::radius;
    CHECK_THROWS(explain(sp, policy, 3, no_ball));
}

TEST_CASE("a constant policy proves there is no counterfactual", "[search]") {
    const Space sp = make_space({numeric("x", 0, 3), categorical("c", {"a", "b"}), cyclic("h", 3)}, Metric::hybrid);
    FunctionPolicy policy([](StateIndex) { return 2; });
    const Explanation ex = explain(sp, policy, 5, {});
    CHECK(ex.region.size() == sp.size);
    CHECK(ex.status == CounterfactualStatus::proven_absent);
    CHECK_FALSE(ex.rho);
    CHECK(ex.complete.radius);
}

TEST_CASE("weights: minimal counterfactuals by weighted distance, not by hops", "[search]") {
    // x costs 3 per step, c costs 1: the change of c (distance 1) wins over x +-1 (distance 3)
    // even though both are one hop away; a second c-change lies at distance 1 too.
    const Space sp = make_space({numeric("x", 0, 4, 3), categorical("c", {"a", "b", "c"})}, Metric::hybrid);
    FunctionPolicy policy([&](StateIndex s) {
        const auto p = positions_of(sp, s);
        return p[0] != 2 || p[1] == 2 ? 1 : 0;
    });
    const StateIndex seed = state_index(sp, Positions{2, 0});
    SearchOptions opt;
    opt.mode = Mode::cutoff;
    const Explanation ex = explain(sp, policy, seed, opt);
    CHECK(ex.rho == 1);
    REQUIRE(ex.minimal.size() == 1);
    CHECK(ex.minimal[0].state == state_index(sp, Positions{2, 2}));
    CHECK(ex.region.size() == 2);  // (2,a) and (2,b) at distance 1
}

TEST_CASE("frozen factors are never perturbed", "[search]") {
    Factor f = numeric("f", 0, 1);
    f.frozen = true;
    const Space sp = make_space({numeric("x", 0, 2), f}, Metric::hybrid);
    FunctionPolicy policy([&](StateIndex s) { return position(sp, s, 1) == 1 ? 1 : 0; });
    const Explanation ex = explain(sp, policy, 0, {});
    CHECK(ex.region.size() == 3);
    CHECK(ex.status == CounterfactualStatus::proven_absent);  // within the seed's f = 0 slice
}

TEST_CASE("budgets: stopped, counts reached and honest flags", "[search]") {
    const Space sp = line();
    auto policy = band(0, 6);
    SearchOptions opt;
    opt.max_expanded = 4;
    Explanation ex = explain(sp, policy, 3, opt);
    CHECK(ex.stopped == StopReason::max_expanded);
    CHECK(ex.stats.opened == 4);
    CHECK_FALSE(ex.complete.region);
    CHECK(ex.status == CounterfactualStatus::unknown);

    opt = {};
    opt.max_policy_queries = 3;
    ex = explain(sp, policy, 3, opt);
    CHECK(ex.stopped == StopReason::max_policy_queries);
    CHECK(ex.stats.policy_queries == 3);

    opt = {};
    opt.max_depth = 1;
    ex = explain(sp, policy, 3, opt);
    CHECK(ex.stopped == StopReason::max_depth);
    CHECK(ex.region == std::vector<StateIndex>{2, 3, 4});

    // Enough budget to reach rho (x = 7 at distance 4) but not every tie elsewhere.
    opt = {};
    opt.max_expanded = 100;
    ex = explain(sp, policy, 3, opt);
    CHECK_FALSE(ex.stopped);
    CHECK(ex.rho == 4);
    opt.max_expanded = 0;
    CHECK_THROWS(explain(sp, policy, 3, opt));
}

TEST_CASE("batch size does not change the answer", "[search]") {
    const Spec taxi = taxi_spec();
    const auto policy =
        load_policy(taxi, identify_policy_file(std::string(RRCF_SOURCE_DIR) + "/policies/taxi-v3/optimal.csv"));
    const StateIndex seed = parse_state(taxi.space, "0,1,2,1", "s");
    SearchOptions one;
    one.batch_size = 1;
    const Explanation a = explain(taxi.space, *policy, seed, one);
    const Explanation b = explain(taxi.space, *policy, seed, {});
    CHECK(a.region == b.region);
    CHECK(a.boundary.size() == b.boundary.size());
    CHECK(a.stats.visited == b.stats.visited);
    CHECK(a.region.size() == 180);
    CHECK(a.rho == 1);
}

TEST_CASE("options that cannot be searched are refused by name, before any search", "[search]") {
    const Space small = make_space({numeric("x", 0, 3)}, Metric::hybrid);
    SearchOptions o;
    CHECK_FALSE(options_refusal(small, o));
    o.mode = Mode::radius;
    REQUIRE(options_refusal(small, o));
    CHECK(options_refusal(small, o)->option == "mode");
    o.max_distance = 1;
    CHECK_FALSE(options_refusal(small, o));
    for (auto budget : {&SearchOptions::max_expanded, &SearchOptions::max_policy_queries}) {
        SearchOptions b;
        b.*budget = 0;
        REQUIRE(options_refusal(small, b));
        CHECK(options_refusal(small, b)->option ==
              (budget == &SearchOptions::max_expanded ? "max_expanded" : "max_policy_queries"));
        b.*budget = 1;  // the seed alone
        CHECK_FALSE(options_refusal(small, b));
    }
    SearchOptions depth;
    depth.max_depth = 3;
    CHECK_FALSE(options_refusal(small, depth));
    const Space huge = make_space({numeric("a", 0, (1 << 21) - 1), numeric("b", 0, (1 << 20) - 1)}, Metric::hybrid);  // 2^41 states
    REQUIRE(options_refusal(huge, depth));
    CHECK(options_refusal(huge, depth)->option == "max_depth");
    FunctionPolicy policy([](StateIndex) { return 0; });
    CHECK_THROWS_AS(explain(huge, policy, 0, depth), std::invalid_argument);
}
