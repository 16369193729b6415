// Constraints against the definitions: random constraints and forbidden
// assignments on random small spaces; the region, the boundary, the metric
// minimum (--cf-search ball) and --target compared set by set.
#include <catch2/catch.hpp>

#include "helpers.hpp"
#include "oracle.hpp"
#include "random_case.hpp"
#include "random_validity.hpp"
#include "rrcf/checkpoint.hpp"
#include "rrcf/search.hpp"
#include "rrcf/spec.hpp"
#include "rrcf/validity.hpp"

using namespace rrcf;
using namespace rrcf::test;

namespace {

// Calls f(rng, iteration, case, validity, oracle) for each of `n` random cases
// with constraints (a valid seed, some states invalid); skips the rare draw with none.
template <class F>
void for_constrained_cases(std::uint64_t seed, int n, F&& f) {
    std::mt19937_64 rng(seed);
    for (int iteration = 0; iteration < n; ++iteration) {
        Case c;
        RandomValidity v;
        if (!constrained_case(rng, c, v)) continue;
        const Oracle o{c.space, c.actions, c.seed, v.mask};
        f(rng, iteration, c, v, o);
    }
}

struct Run {
    Explanation ex;
    std::uint64_t invalid_asked = 0;
};

Run run(const Case& c, const RandomValidity& v, SearchOptions o) {
    const auto filter = make_state_filter(c.space, v.validity);
    o.validity = filter.get();
    Run r;
    FunctionPolicy policy([&](StateIndex s) {
        if (!v.mask[s]) ++r.invalid_asked;
        return c.actions[s];
    });
    r.ex = explain(c.space, policy, c.seed, o);
    return r;
}

// The walk opens the slice's states, valid or not, in order of (distance, index):
// after `opened` of them, what they prove (Oracle::proof) is what it must claim.
void require_walk_outcome(const Oracle& o, const SearchOptions& opt, const Explanation& ex) {
    std::vector<StateIndex> order;
    for (StateIndex s = 0; s < o.space.size; ++s)
        if (o.in_slice(s)) order.push_back(s);
    std::stable_sort(order.begin(), order.end(),
                     [&](StateIndex a, StateIndex b) { return o.dist(o.seed, a) < o.dist(o.seed, b); });
    const std::set<StateIndex> opened(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(ex.walk->opened));
    const std::set<StateIndex> reachable(order.begin(), order.end());
    if (ex.walk->stopped == StopReason::max_expanded) REQUIRE(ex.walk->opened == *opt.max_expanded);
    const Oracle::Proof p = o.proof(opened, reachable);
    REQUIRE(ex.complete.radius == p.radius);
    REQUIRE(ex.complete.tied_minima == p.tied);
    REQUIRE(ex.rho == (p.radius && p.tied ? p.found : std::nullopt));
    std::set<StateIndex> at_found;
    for (StateIndex s : opened)
        if (p.found && o.ok(s) && o.actions[s] != o.actions[o.seed] && o.dist(o.seed, s) == *p.found)
            at_found.insert(s);
    REQUIRE(states_of(ex.minimal) == at_found);
    const auto status = p.radius && p.tied
                            ? (p.found ? CounterfactualStatus::found : CounterfactualStatus::proven_absent)
                            : CounterfactualStatus::unknown;
    REQUIRE(ex.status == status);
    REQUIRE(ex.metric_minimal == (status != CounterfactualStatus::unknown));
}

// Without budgets an exact search under constraints certifies everything: the
// region's own rho and ties, and metric minimality exactly when no invalid
// neighbour of the region lies nearer than rho.
void require_constrained_outcome(const Oracle& o, const std::set<StateIndex>& R, const std::set<StateIndex>& C,
                                 const Explanation& ex) {
    REQUIRE((ex.complete.region && ex.complete.boundary && ex.complete.radius && ex.complete.tied_minima));
    std::optional<Distance> rho, invalid;
    for (StateIndex s : C) rho = rho ? std::min(*rho, o.dist(o.seed, s)) : o.dist(o.seed, s);
    for (StateIndex r : R)
        for (StateIndex t : o.neighbours(r))
            if (!o.ok(t)) invalid = invalid ? std::min(*invalid, o.dist(o.seed, t)) : o.dist(o.seed, t);
    REQUIRE(ex.rho == rho);
    REQUIRE(ex.status == (rho ? CounterfactualStatus::found : CounterfactualStatus::proven_absent));
    REQUIRE(ex.nearest_invalid == invalid);
    REQUIRE(ex.metric_minimal == (!invalid || (rho && *invalid >= *rho)));
}

}  // namespace

TEST_CASE("the filter agrees with the rule computed directly", "[constraints]") {
    std::mt19937_64 rng(1);
    for (int i = 0; i < 300; ++i) {
        const Case c = random_case(rng);
        const RandomValidity v = random_validity(c.space, rng);
        const auto filter = make_state_filter(c.space, v.validity);
        for (StateIndex s = 0; s < c.space.size; ++s) {
            REQUIRE(filter->valid(s) == v.mask[s]);
            REQUIRE(invalid_reason(c.space, v.validity, s).has_value() == !v.mask[s]);
        }
    }
}

TEST_CASE("region search under constraints equals the definitions", "[constraints][crosscheck]") {
    int not_minimal = 0, minimal = 0;
    for_constrained_cases(
        2026, 600, [&](std::mt19937_64&, int iteration, const Case& c, const RandomValidity& v, const Oracle& o) {
            INFO("iteration " << iteration << " size " << c.space.size << " seed " << c.seed);
            const Run r = run(c, v, {});
            const Explanation& ex = r.ex;
            REQUIRE(r.invalid_asked == 0);
            const auto R = o.region();
            const auto C = o.boundary(R);
            REQUIRE(states_of(ex.region) == R);
            REQUIRE(states_of(ex.boundary) == C);
            REQUIRE(ex.stats.visited == R.size() + C.size());  // invalid states are not counted
            // rho and the minimal counterfactuals: the nearest of the boundary.
            std::optional<Distance> region_rho;
            for (StateIndex s : C)
                region_rho = region_rho ? std::min(*region_rho, o.dist(c.seed, s)) : o.dist(c.seed, s);
            REQUIRE(ex.rho == region_rho);
            // Provably metric-minimal exactly when no invalid state lies nearer than rho.
            const auto invalid = o.nearest_invalid();
            const bool expected = region_rho ? (!invalid || *invalid >= *region_rho) : !invalid;
            REQUIRE(ex.metric_minimal == expected);
            if (ex.metric_minimal) {
                REQUIRE(ex.rho == o.rho());
                REQUIRE(states_of(ex.minimal) == o.minimal());
                ++minimal;
            } else {
                ++not_minimal;
            }
        });
    CHECK(minimal > 50);
    CHECK(not_minimal > 50);
}

TEST_CASE("cut-short searches under constraints keep their flags honest", "[constraints][crosscheck]") {
    for_constrained_cases(
        77, 1000, [&](std::mt19937_64& rng, int iteration, const Case& c, const RandomValidity& v, const Oracle& o) {
            const auto R = o.region();
            const auto C = o.boundary(R);
            SearchOptions opt;
            opt.mode = iteration % 2 ? Mode::cutoff : Mode::exact;
            if (iteration % 3)
                opt.max_expanded = std::uniform_int_distribution<std::uint64_t>(1, R.size() + C.size() + 1)(rng);
            INFO("iteration " << iteration);
            const Run r = run(c, v, opt);
            const Explanation& ex = r.ex;
            REQUIRE(r.invalid_asked == 0);
            std::optional<Distance> region_rho;
            std::set<StateIndex> region_minimal;
            for (StateIndex s : C) {
                const Distance d = o.dist(c.seed, s);
                if (!region_rho || d < *region_rho) region_minimal.clear(), region_rho = d;
                if (d == *region_rho) region_minimal.insert(s);
            }
            for (StateIndex s : states_of(ex.region)) REQUIRE(R.count(s));
            if (ex.complete.radius) REQUIRE(ex.rho == region_rho);
            if (ex.status == CounterfactualStatus::found) REQUIRE(states_of(ex.minimal) == region_minimal);
            if (ex.metric_minimal && ex.rho) {
                REQUIRE(ex.rho == o.rho());
                REQUIRE(states_of(ex.minimal) == o.minimal());
            }
            if (opt.mode == Mode::exact && !opt.max_expanded) require_constrained_outcome(o, R, C, ex);
        });
}

TEST_CASE("ball counterfactual search finds the metric minimum over valid states", "[constraints][crosscheck]") {
    std::mt19937_64 rng(5);
    int budgeted = 0;
    for (int iteration = 0; iteration < 800; ++iteration) {
        Case c;
        RandomValidity v;
        const bool constrained = iteration % 5 != 0;
        if (constrained) {
            if (!constrained_case(rng, c, v)) continue;
        } else {
            c = random_case(rng);  // without constraints: ball and region agree
            v.mask.assign(c.space.size, true);
        }
        const Oracle o{c.space, c.actions, c.seed, v.mask};
        SearchOptions opt;
        opt.cf_search = CfSearch::ball;
        opt.mode = static_cast<Mode>(iteration % 2);
        const bool budget = iteration % 4 == 3;
        if (budget) {
            opt.max_expanded = std::uniform_int_distribution<std::uint64_t>(1, c.space.size)(rng);
            ++budgeted;
        }
        INFO("iteration " << iteration);
        const Run r = run(c, v, opt);
        const Explanation& ex = r.ex;
        REQUIRE(r.invalid_asked == 0);
        REQUIRE(ex.walk);
        std::optional<Distance> rho;
        const auto minimal = o.nearest([&](ActionId a) { return a != c.actions[c.seed]; }, rho);
        if (!budget) {
            REQUIRE(ex.rho == rho);
            REQUIRE(states_of(ex.minimal) == minimal);
            REQUIRE(ex.status == (rho ? CounterfactualStatus::found : CounterfactualStatus::proven_absent));
            REQUIRE(ex.metric_minimal);
            if (!constrained) {
                SearchOptions region_opt;
                FunctionPolicy p([&](StateIndex s) { return c.actions[s]; });
                const Explanation plain = explain(c.space, p, c.seed, region_opt);
                REQUIRE(plain.rho == ex.rho);
                REQUIRE(states_of(plain.minimal) == states_of(ex.minimal));
            }
        } else {
            REQUIRE(ex.walk->opened <= *opt.max_expanded);
            if (ex.status == CounterfactualStatus::found) {
                REQUIRE(ex.rho == rho);
                REQUIRE(states_of(ex.minimal) == minimal);
            }
            if (ex.complete.radius && rho) REQUIRE(ex.minimal.front().distance == *rho);
            if (ex.status == CounterfactualStatus::proven_absent) REQUIRE(!rho);
            require_walk_outcome(o, opt, ex);
        }
    }
    CHECK(budgeted > 100);
}

TEST_CASE("targets: the walk finds the nearest valid states choosing each action", "[constraints][crosscheck]") {
    int absent = 0, found = 0;
    for_constrained_cases(
        6, 800, [&](std::mt19937_64& rng, int iteration, const Case& c, const RandomValidity& v, const Oracle& o) {
            SearchOptions opt;
            opt.targets = {0, 1, 2, 3, 4};  // 4: an action no random policy takes
            if (iteration % 3 == 0) opt.max_distance = std::uniform_int_distribution<Distance>(0, 4)(rng);
            INFO("iteration " << iteration);
            const Run r = run(c, v, opt);
            REQUIRE(r.invalid_asked == 0);
            REQUIRE(r.ex.targets.size() == 5);
            for (const TargetResult& t : r.ex.targets) {
                std::optional<Distance> d;
                const auto states = o.nearest([&](ActionId a) { return a == t.action; }, d);
                if (opt.max_distance && (!d || *d > *opt.max_distance)) {
                    REQUIRE(t.status != TargetStatus::found);
                    REQUIRE(t.states.empty());
                    continue;
                }
                if (!d) {
                    // Without a bound, an action never taken is proven absent, not an error.
                    REQUIRE(t.status == (opt.max_distance ? TargetStatus::not_found : TargetStatus::proven_absent));
                    ++absent;
                    continue;
                }
                REQUIRE(t.status == TargetStatus::found);
                REQUIRE(t.distance == d);
                REQUIRE(states_of(t.states) == states);
                ++found;
            }
        });
    CHECK(found > 500);
    CHECK(absent > 300);
}

TEST_CASE("a wall across the only short path: region and ball differ, and the report says so", "[constraints]") {
    // A 7x4 grid; the column x=3 is a wall except at y=3. The seed (2,0) says GO;
    // STOP is just behind the wall at (4,0), metric distance 2; the gap (3,3)
    // says LEFT, so the region (the 12 states left of the wall) never gets past it.
    const Spec spec = load_spec(std::string(RRCF_SOURCE_DIR) + "/tests/fixtures/constraints/wall.yaml");
    const Space& sp = spec.space;
    auto at = [&](std::uint64_t x, std::uint64_t y) { return state_index(sp, std::vector<std::uint64_t>{x, y}); };
    const auto filter = make_state_filter(sp, spec.validity);
    auto pi = [&](StateIndex s) { return s == at(4, 0) ? 1 : s == at(3, 3) ? 2 : 0; };
    SearchOptions opt;
    opt.validity = filter.get();
    FunctionPolicy p1(pi);
    const Explanation region = explain(sp, p1, at(2, 0), opt);
    REQUIRE(region.region.size() == 12);
    REQUIRE(region.rho == Distance{4});
    REQUIRE(region.minimal.size() == 1);
    REQUIRE(region.minimal[0].state == at(3, 3));
    REQUIRE(region.nearest_invalid == Distance{1});
    REQUIRE(!region.metric_minimal);  // an invalid state lies nearer than rho

    opt.cf_search = CfSearch::ball;
    FunctionPolicy p2(pi);
    const Explanation ball = explain(sp, p2, at(2, 0), opt);
    REQUIRE(ball.region.size() == 12);  // the region is the same
    REQUIRE(ball.rho == Distance{2});
    REQUIRE(ball.metric_minimal);
    REQUIRE(ball.minimal.size() == 1);
    REQUIRE(ball.minimal[0].state == at(4, 0));
    REQUIRE(ball.walk->invalid >= 1);

    opt.targets = {2};
    FunctionPolicy p3(pi);
    const Explanation why_not_left = explain(sp, p3, at(2, 0), opt);
    REQUIRE(why_not_left.targets.size() == 1);
    REQUIRE(why_not_left.targets[0].status == TargetStatus::found);
    REQUIRE(why_not_left.targets[0].distance == Distance{4});
}

TEST_CASE("constraint errors name the line and the problem", "[constraints]") {
    auto spec_with = [](const std::string& extra) {
        return "name: t\nfactors:\n  - {name: x, kind: numeric, range: [0, 3]}\n"
               "  - {name: P, kind: categorical, values: [R, G]}\n  - {name: D, kind: categorical, values: [G, R]}\n"
               "actions: [A, B]\n" +
               extra;
    };
    REQUIRE_THROWS_WITH(parse_spec(spec_with("constraints:\n  - x +\n"), "s.yaml"), Catch::Contains("s.yaml:8"));
    REQUIRE_THROWS_WITH(parse_spec(spec_with("constraints:\n  - y == 1\n"), "s.yaml"),
                        Catch::Contains("unknown name 'y'"));
    REQUIRE_THROWS_WITH(parse_spec(spec_with("constraints:\n  - x = 1\n"), "s.yaml"),
                        Catch::Contains("compare with =="));
    REQUIRE_THROWS_WITH(parse_spec(spec_with("constraints:\n  - P == R\n"), "s.yaml"),
                        Catch::Contains("different positions"));  // R is 0 in P, 1 in D
    REQUIRE_THROWS_WITH(parse_spec(spec_with("forbid:\n  - {z: 1}\n"), "s.yaml"),
                        Catch::Contains("unknown factor 'z'"));
    REQUIRE_THROWS_WITH(parse_spec(spec_with("forbid:\n  - {x: 9}\n"), "s.yaml"), Catch::Contains("s.yaml:8"));
    REQUIRE_THROWS_WITH(parse_spec(spec_with("forbid:\n  - {}\n"), "s.yaml"), Catch::Contains("every state"));
    const Spec ok =
        parse_spec(spec_with("constraints:\n  - x < 3 && !(x == 0 && P == 1)\nforbid:\n  - {x: 1, D: R}\n"), "s.yaml");
    REQUIRE(ok.validity.constraints.size() == 1);
    REQUIRE(ok.validity.forbid.size() == 1);
    REQUIRE(invalid_reason(ok.space, ok.validity, state_index(ok.space, std::vector<std::uint64_t>{3, 0, 0}))
                ->find("violates") != std::string::npos);
    REQUIRE(invalid_reason(ok.space, ok.validity, state_index(ok.space, std::vector<std::uint64_t>{1, 0, 1}))
                ->find("forbidden") != std::string::npos);
    REQUIRE(!invalid_reason(ok.space, ok.validity, state_index(ok.space, std::vector<std::uint64_t>{1, 0, 0})));
}

TEST_CASE("a constrained search resumed from a checkpoint file ends as the uninterrupted one",
          "[constraints][checkpoint]") {
    const std::string dir = temp_dir();
    int resumed = 0;
    for_constrained_cases(
        11, 400, [&](std::mt19937_64& rng, int iteration, const Case& c, const RandomValidity& v, const Oracle&) {
            SearchOptions opt;
            opt.mode = static_cast<Mode>(iteration % 3);  // exact, cutoff, radius
            if (opt.mode == Mode::radius) opt.max_distance = std::uniform_int_distribution<Distance>(0, 4)(rng);
            opt.cf_search = iteration % 4 < 2 ? CfSearch::region : CfSearch::ball;
            const Run whole = run(c, v, opt);
            SearchOptions first = opt;
            first.keep_continuation = true;
            first.max_expanded = std::uniform_int_distribution<std::uint64_t>(1, whole.ex.stats.opened)(rng);
            const Run stopped = run(c, v, first);
            if (!stopped.ex.continuation) return;
            INFO("iteration " << iteration);
            // Through the file, as rrcf explain --checkpoint and --resume-from go.
            const std::string path = dir + "/c" + std::to_string(iteration);
            CheckpointKey key;
            key.seed = c.seed;
            key.mode = to_string(opt.mode);
            key.max_distance = opt.max_distance;
            write_checkpoint(path, key, *stopped.ex.continuation, true);
            const Continuation from = read_checkpoint(path, key);
            const auto filter = make_state_filter(c.space, v.validity);
            SearchOptions rest = opt;
            rest.validity = filter.get();
            FunctionPolicy policy([&](StateIndex s) { return c.actions[s]; });
            const Explanation ex = resume(c.space, policy, from, rest);
            REQUIRE(states_of(ex.region) == states_of(whole.ex.region));
            REQUIRE(states_of(ex.boundary) == states_of(whole.ex.boundary));
            REQUIRE(states_of(ex.minimal) == states_of(whole.ex.minimal));
            REQUIRE(ex.rho == whole.ex.rho);
            REQUIRE(ex.status == whole.ex.status);
            REQUIRE(ex.metric_minimal == whole.ex.metric_minimal);
            REQUIRE(ex.nearest_invalid == whole.ex.nearest_invalid);
            REQUIRE(ex.stats.visited == whole.ex.stats.visited);
            REQUIRE(ex.stats.opened == whole.ex.stats.opened);
            ++resumed;
        });
    CHECK(resumed > 100);
}
