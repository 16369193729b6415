// The bounds engine (src/core/box_search.cpp) against the definitions and the
// queue, on random tables whose policy proves a box's action the way a
// network's bounds do: only when every state of the box takes it, and not
// always (a bound that is too loose), so that boxes are split and asked.
#include <catch2/catch.hpp>

#include <random>

#include "core/box_search.hpp"
#include "oracle.hpp"
#include "random_case.hpp"
#include "rrcf/box.hpp"
#include "rrcf/search.hpp"
#include "same_explanation.hpp"

using namespace rrcf;
using namespace rrcf::test;

namespace {

class BoxedTable final : public Policy {
public:
    BoxedTable(const Space& space, const std::vector<ActionId>& actions, int declines_percent, std::uint64_t salt)
        : space_(space), actions_(actions), declines_(declines_percent), salt_(salt) {}
    void act(std::span<const StateIndex> states, std::span<ActionId> out) override {
        for (std::size_t i = 0; i < states.size(); ++i) out[i] = actions_[states[i]];
        asked += states.size();
    }
    std::optional<ActionId> box_action(const Box& box, double) override {
        ++bounded;
        std::uint64_t h = salt_;  // declines as a function of the box, so reruns agree
        for (std::size_t j = 0; j < box.lo.size(); ++j) h = (h ^ (box.lo[j] * 31 + box.hi[j])) * 0x9E3779B97F4A7C15ull;
        if (static_cast<int>((h >> 33) % 100) < declines_) return std::nullopt;
        std::optional<ActionId> one;
        bool same = true;
        for_each_state(space_, box, [&](StateIndex s) {
            if (!one) one = actions_[s];
            same = same && actions_[s] == *one;
        });
        if (!same) return std::nullopt;
        return one;
    }
    std::optional<std::string> box_refusal() const override { return std::nullopt; }
    std::uint64_t asked = 0, bounded = 0;

private:
    const Space& space_;
    const std::vector<ActionId>& actions_;
    int declines_;
    std::uint64_t salt_;
};

// Up to 20,000 states in 1 to 5 factors of up to 30 values: boxes past the
// size the engine asks state by state, on every kind and metric.
Case wide_case(std::mt19937_64& rng) {
    return sized_case(rng, {.min_factors = 1, .max_factors = 5, .max_states = 20000, .max_values = 30});
}

// Everything a report claims, equal; the counts of work are the engine's own.
void require_same_answer(const Explanation& a, const Explanation& b) {
    Explanation x = a, y = b;
    x.stats = y.stats = {};
    require_same(x, y);
    REQUIRE(a.boxes.has_value() == b.boxes.has_value());
}

void check(const Case& c, std::mt19937_64& rng) {
    SearchOptions opt;
    if (std::uniform_int_distribution<int>(0, 3)(rng) == 0)
        opt.boundary_limit = std::uniform_int_distribution<std::uint64_t>(0, 40)(rng);
    opt.engine = Engine::queue;
    BoxedTable queue_policy(c.space, c.actions, 0, 0);
    const Explanation queue = explain(c.space, queue_policy, c.seed, opt);
    opt.engine = Engine::bounds;
    const int declines = std::uniform_int_distribution<int>(0, 2)(rng) * 40;  // 0, 40 or 80 percent
    BoxedTable policy(c.space, c.actions, declines, rng());
    const bool union_of_boxes = rng() % 2;  // the boundary counted as a union of boxes, else by sorting its states
    box_testing::boundary_states_sorted = union_of_boxes ? 0 : std::uint64_t{1} << 23;
    const Explanation boxes = explain(c.space, policy, c.seed, opt);
    box_testing::boundary_states_sorted = std::uint64_t{1} << 23;
    INFO("states " << c.space.size << ", seed " << c.seed << ", declines " << declines << "%");
    require_same_answer(boxes, queue);
    REQUIRE(boxes.stats.policy_queries == policy.asked);
    REQUIRE(boxes.stats.boxes_bounded == policy.bounded);
    REQUIRE(boxes.stats.policy_queries <= c.space.size + 1);  // each state at most once, the seed twice

    const Oracle o{c.space, c.actions, c.seed};  // and by the definitions
    const auto R = o.region();
    REQUIRE(states_of(boxes.region) == R);
    REQUIRE(boxes.boundary_size == o.boundary(R).size());
}

}  // namespace

TEST_CASE("the bounds engine equals the definitions and the queue on small random spaces", "[boxes][crosscheck]") {
    std::mt19937_64 rng(0xB0C5);
    for (int i = 0; i < 1500; ++i) {
        INFO("case " << i);
        check(random_case(rng), rng);
    }
}

TEST_CASE("the bounds engine equals the definitions and the queue on wide random spaces", "[boxes][crosscheck]") {
    std::mt19937_64 rng(0xB0C6);
    for (int i = 0; i < 200; ++i) {
        INFO("case " << i);
        check(wide_case(rng), rng);
    }
}

TEST_CASE("a region past what is kept as states is given as its boxes, exactly", "[boxes]") {
    // 2^25 states, action 1 only in the corner x < 3, y < 3 of the first two factors.
    const Space sp = make_space({numeric("x", 0, 1023), numeric("y", 0, 1023), numeric("z", 0, 31)}, Metric::hybrid);
    std::vector<ActionId> actions(sp.size, 0);
    for (StateIndex s = 0; s < sp.size; ++s)
        if (position(sp, s, 0) < 3 && position(sp, s, 1) < 3) actions[s] = 1;
    BoxedTable policy(sp, actions, 0, 7);
    SearchOptions opt;
    opt.engine = Engine::bounds;
    opt.boundary_limit = 100'000;
    const StateIndex seed = state_index(sp, std::vector<std::uint64_t>{500, 500, 4});
    const Explanation ex = explain(sp, policy, seed, opt);
    REQUIRE(ex.boxes);
    REQUIRE(ex.region.size() == 0);
    REQUIRE(ex.region_size() == sp.size - 9 * 32);
    std::uint64_t sum = 0;
    bool all_a0 = true;
    for (const Box& b : ex.boxes->boxes) {
        sum += box_size(b);
        for_each_state(sp, b, [&](StateIndex s) { all_a0 = all_a0 && actions[s] == 0; });
    }
    REQUIRE(all_a0);
    REQUIRE(sum == ex.region_size());
    REQUIRE(region_states(sp, ex).size() == ex.region_size());
    REQUIRE(ex.boundary_size == 5 * 32);  // (0..2, 2) and (2, 0..1), every z
    REQUIRE(ex.rho == 498 + 498);          // (2, 2, 4)
    REQUIRE(ex.minimal.size() == 1);
    REQUIRE(ex.status == CounterfactualStatus::found);
    REQUIRE(ex.stats.policy_queries < 10'000);  // the corner's neighbourhood, not the space
}

TEST_CASE("the bounds engine stops on its budgets with nothing certified", "[boxes]") {
    std::mt19937_64 rng(0xB0C7);
    const Case c = wide_case(rng);
    BoxedTable policy(c.space, c.actions, 40, 3);
    SearchOptions opt;
    opt.engine = Engine::bounds;
    opt.max_expanded = 1;
    const Explanation ex = explain(c.space, policy, c.seed, opt);
    if (ex.stopped) {
        REQUIRE(ex.stopped == StopReason::max_expanded);
        REQUIRE_FALSE(ex.complete.region);
        REQUIRE_FALSE(ex.rho);
        REQUIRE(ex.status == CounterfactualStatus::unknown);
    }
    opt.max_expanded.reset();
    opt.max_policy_queries = 1;  // the seed alone
    const Explanation one = explain(c.space, policy, c.seed, opt);
    REQUIRE(one.stopped == StopReason::max_policy_queries);
    REQUIRE_FALSE(one.complete.boundary);
}

TEST_CASE("auto tries the bounds engine on a large space and hands a policy it cannot prove to the queue", "[boxes]") {
    const Space sp = make_space({numeric("x", 0, 1999), numeric("y", 0, 999)}, Metric::hybrid);
    std::vector<ActionId> actions(sp.size, 0);  // one large region, its edge a diagonal
    for (StateIndex s = 0; s < sp.size; ++s) actions[s] = position(sp, s, 0) + position(sp, s, 1) > 2500;
    SearchOptions opt;
    opt.engine = Engine::queue;
    BoxedTable never(sp, actions, 100, 0);  // proves nothing
    const Explanation queue = explain(sp, never, 5000, opt);
    opt.engine = Engine::automatic;
    BoxedTable tried(sp, actions, 100, 0);
    const Explanation automatic = explain(sp, tried, 5000, opt);
    REQUIRE(tried.bounded >= 2048);            // the trial ran
    REQUIRE(automatic.stats.boxes_bounded == 0);  // then the queue answered
    require_same_answer(automatic, queue);
    const std::vector<ActionId> zeros(sp.size, 0);  // one action everywhere: one box
    BoxedTable proves(sp, zeros, 0, 0);  // (it keeps a reference: the table must outlive it)
    const Explanation boxed = explain(sp, proves, 5000, opt);
    REQUIRE(boxed.stats.boxes_certified >= 1);
    REQUIRE(boxed.status == CounterfactualStatus::proven_absent);
}

TEST_CASE("the bounds engine refuses what it cannot answer, and auto passes it by", "[boxes]") {
    const Space sp = make_space({numeric("x", 0, 9)}, Metric::hybrid);
    FunctionPolicy table([](StateIndex s) { return static_cast<ActionId>(s > 4); });
    SearchOptions opt;
    opt.engine = Engine::bounds;
    REQUIRE(bounds_refusal(table, opt) == "a policy that answers state by state (a table or a program)");
    REQUIRE_THROWS_AS(explain(sp, table, 0, opt), std::invalid_argument);
    std::vector<ActionId> actions(10, 0);
    BoxedTable boxed(sp, actions, 0, 0);
    for (auto [set, why] : std::initializer_list<std::pair<void (*)(SearchOptions&), const char*>>{
             {[](SearchOptions& o) { o.mode = Mode::cutoff; }, "mode cutoff (it answers exact mode only)"},
             {[](SearchOptions& o) { o.max_distance = 3; }, "a maximum distance"},
             {[](SearchOptions& o) { o.max_depth = 3; }, "a maximum depth"},
             {[](SearchOptions& o) { o.keep_continuation = true; }, "a checkpoint"}}) {
        SearchOptions o = opt;
        set(o);
        REQUIRE(bounds_refusal(boxed, o) == why);
    }
    struct AllValid final : StateFilter {
        bool valid(StateIndex) const override { return true; }
    } all_valid;
    SearchOptions constrained = opt;
    constrained.validity = &all_valid;
    REQUIRE(bounds_refusal(boxed, constrained) ==
            "constraints (a box's bounds cannot tell which of its states exist)");
    const Space mid = make_space({numeric("x", 0, 999), numeric("y", 0, 99)}, Metric::hybrid);  // 10^5 states
    std::vector<ActionId> zeros(mid.size, 0);
    BoxedTable small(mid, zeros, 0, 0);
    opt.engine = Engine::automatic;  // at most 10^6 states: the queue, not the bounds
    const Explanation ex = explain(mid, small, 0, opt);
    REQUIRE(small.bounded == 0);
    REQUIRE(ex.region_size() == mid.size);
}
