// The search against the definitions, set by set, on many random small spaces
// (mixed kinds, weights, frozen factors, every metric) and random policies.
#include <catch2/catch.hpp>

#include "helpers.hpp"
#include "oracle.hpp"
#include "rrcf/search.hpp"

using namespace rrcf;
using namespace rrcf::test;

namespace {

struct Case {
    Space space;
    std::vector<ActionId> actions;
    StateIndex seed = 0;
};

Case random_case(std::mt19937_64& rng) {
    auto pick = [&](int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); };
    std::vector<Factor> fs;
    const int k = pick(1, 4);
    const bool weighted = pick(0, 1);
    for (int j = 0; j < k; ++j) {
        Factor f;
        f.name = "f" + std::to_string(j);
        f.kind = static_cast<FactorKind>(pick(0, 2));
        f.size = static_cast<std::uint64_t>(pick(1, k <= 2 ? 7 : 5));
        f.lo = f.kind == FactorKind::numeric ? pick(-3, 3) : 0;
        f.weight = weighted ? static_cast<std::uint64_t>(pick(1, 3)) : 1;
        f.frozen = pick(0, 6) == 0;
        fs.push_back(f);
    }
    Case c;
    c.space = make_space(fs, static_cast<Metric>(pick(0, 5) < 4 ? 0 : pick(1, 2)));
    const Space& sp = c.space;
    // Blobby policies: the action of the nearest of a few centres, plus noise,
    // so regions are large and irregular; sometimes constant.
    const int n_actions = pick(1, 4);
    const int n_centres = pick(1, 5);
    std::vector<StateIndex> centres;
    std::vector<ActionId> centre_action;
    for (int i = 0; i < n_centres; ++i) {
        centres.push_back(std::uniform_int_distribution<StateIndex>(0, sp.size - 1)(rng));
        centre_action.push_back(pick(0, n_actions - 1));
    }
    const int noise = pick(0, 3) * 5;  // percent
    c.actions.resize(sp.size);
    for (StateIndex s = 0; s < sp.size; ++s) {
        std::size_t best = 0;
        for (std::size_t i = 1; i < centres.size(); ++i)
            if (distance(sp, s, centres[i]) < distance(sp, s, centres[best])) best = i;
        c.actions[s] = pick(0, 99) < noise ? pick(0, n_actions - 1) : centre_action[best];
    }
    c.seed = std::uniform_int_distribution<StateIndex>(0, sp.size - 1)(rng);
    return c;
}

std::set<StateIndex> as_set(const std::vector<StateIndex>& v) { return {v.begin(), v.end()}; }
std::set<StateIndex> as_set(const StateSet& s) { return as_set(s.to_vector()); }
std::set<StateIndex> as_set(const std::vector<Counterfactual>& v) {
    std::set<StateIndex> s;
    for (const Counterfactual& c : v) s.insert(c.state);
    return s;
}

Explanation run(const Case& c, const SearchOptions& o, std::set<StateIndex>* asked = nullptr) {
    std::vector<int> times(c.space.size, 0);
    FunctionPolicy policy([&](StateIndex s) {
        ++times[s];
        return c.actions[s];
    });
    Explanation ex = explain(c.space, policy, c.seed, o);
    for (StateIndex s = 0; s < c.space.size; ++s) {
        REQUIRE(times[s] <= 1);  // every state is asked at most once
        if (times[s] && asked) asked->insert(s);
    }
    REQUIRE(policy.calls == ex.stats.policy_queries);
    return ex;
}

void check_distances(const Oracle& o, const Explanation& ex) {
    for (const Counterfactual& c : ex.boundary) {
        REQUIRE(c.distance == o.dist(o.seed, c.state));
        REQUIRE(c.action == o.actions[c.state]);
        REQUIRE(c.action != o.actions[o.seed]);
    }
}

}  // namespace

TEST_CASE("exact mode equals the definitions on random spaces", "[crosscheck]") {
    std::mt19937_64 rng(20261213);
    for (int iteration = 0; iteration < 600; ++iteration) {
        const Case c = random_case(rng);
        const Oracle o{c.space, c.actions, c.seed};
        INFO("iteration " << iteration << " space size " << c.space.size << " seed " << c.seed);
        const Explanation ex = run(c, {});
        const auto R = o.region();
        const auto C = o.boundary(R);
        REQUIRE(ex.seed_action == c.actions[c.seed]);
        REQUIRE(as_set(ex.region) == R);
        REQUIRE(as_set(ex.boundary) == C);
        REQUIRE(as_set(ex.minimal) == o.minimal());
        REQUIRE(ex.rho == o.rho());
        REQUIRE(ex.status == (o.rho() ? CounterfactualStatus::found : CounterfactualStatus::proven_absent));
        REQUIRE((ex.complete.region && ex.complete.boundary && ex.complete.radius && ex.complete.tied_minima));
        REQUIRE(!ex.stopped);
        REQUIRE(ex.stats.visited == R.size() + C.size());
        REQUIRE(ex.stats.opened == ex.stats.visited);
        check_distances(o, ex);
    }
}

TEST_CASE("cutoff mode: the region within rho and exactly the minimal counterfactuals", "[crosscheck]") {
    std::mt19937_64 rng(7);
    for (int iteration = 0; iteration < 600; ++iteration) {
        const Case c = random_case(rng);
        const Oracle o{c.space, c.actions, c.seed};
        INFO("iteration " << iteration);
        SearchOptions opt;
        opt.mode = Mode::cutoff;
        const Explanation ex = run(c, opt);
        const auto R = o.region();
        const auto rho = o.rho();
        std::set<StateIndex> partial;
        for (StateIndex s : R)
            if (!rho || o.dist(c.seed, s) <= *rho) partial.insert(s);
        REQUIRE(as_set(ex.region) == partial);
        REQUIRE(as_set(ex.minimal) == o.minimal());
        REQUIRE(as_set(ex.boundary) == o.minimal());
        REQUIRE(ex.rho == rho);
        REQUIRE(ex.complete.radius);
        REQUIRE(ex.complete.tied_minima);
        if (!rho) REQUIRE(ex.status == CounterfactualStatus::proven_absent);
        // Never more work than the exact search.
        REQUIRE(ex.stats.opened <= R.size() + o.boundary(R).size());
        check_distances(o, ex);
    }
}

TEST_CASE("radius mode: the component inside the ball and the counterfactuals met in it", "[crosscheck]") {
    std::mt19937_64 rng(99);
    for (int iteration = 0; iteration < 600; ++iteration) {
        const Case c = random_case(rng);
        const Oracle o{c.space, c.actions, c.seed};
        SearchOptions opt;
        opt.mode = Mode::radius;
        opt.max_distance = std::uniform_int_distribution<Distance>(0, 4)(rng);
        INFO("iteration " << iteration << " D " << *opt.max_distance);
        const Explanation ex = run(c, opt);
        const auto Rb = o.region(*opt.max_distance);
        const auto Cb = o.boundary(Rb, *opt.max_distance);
        REQUIRE(as_set(ex.region) == Rb);
        REQUIRE(as_set(ex.boundary) == Cb);
        const auto rho = o.rho();
        if (rho && *rho <= *opt.max_distance) {
            REQUIRE(ex.status == CounterfactualStatus::found);
            REQUIRE(ex.rho == rho);
            REQUIRE(as_set(ex.minimal) == o.minimal());
        } else {
            REQUIRE(!ex.rho);
            REQUIRE(ex.status == (!rho && as_set(ex.region) == o.region() ? CounterfactualStatus::proven_absent
                                                                          : CounterfactualStatus::unknown));
        }
        REQUIRE(ex.complete.region == (Rb == o.region() && Cb == o.boundary(o.region()) &&
                                       [&] {  // nothing beyond the ball touches the component
                                           for (StateIndex s : Rb)
                                               for (StateIndex t : o.neighbours(s))
                                                   if (o.dist(c.seed, t) > *opt.max_distance) return false;
                                           return true;
                                       }()));
        REQUIRE(!ex.stopped);
        check_distances(o, ex);
    }
}

TEST_CASE("budget stops keep every completeness flag honest", "[crosscheck]") {
    std::mt19937_64 rng(4242);
    int certified = 0, stopped = 0;
    for (int iteration = 0; iteration < 1500; ++iteration) {
        const Case c = random_case(rng);
        const Oracle o{c.space, c.actions, c.seed};
        const auto R = o.region();
        const auto C = o.boundary(R);
        const std::uint64_t full = R.size() + C.size();
        SearchOptions opt;
        opt.mode = std::uniform_int_distribution<int>(0, 1)(rng) ? Mode::exact : Mode::cutoff;
        auto budget = [&] { return std::uniform_int_distribution<std::uint64_t>(1, full + 1)(rng); };
        switch (iteration % 4) {
            case 0: opt.max_expanded = budget(); break;
            case 1: opt.max_policy_queries = budget(); break;
            case 2: opt.max_depth = budget() - 1; break;
            default: opt.max_expanded = budget(); opt.max_depth = budget(); opt.batch_size = 3;
        }
        INFO("iteration " << iteration);
        std::set<StateIndex> asked;
        const Explanation ex = run(c, opt, &asked);
        if (opt.max_expanded) REQUIRE(ex.stats.opened <= *opt.max_expanded);
        if (opt.max_policy_queries) REQUIRE(ex.stats.policy_queries <= *opt.max_policy_queries);
        const auto region = as_set(ex.region);
        const auto boundary = as_set(ex.boundary);
        for (StateIndex s : region) REQUIRE(R.count(s));
        for (StateIndex s : boundary) REQUIRE(C.count(s));
        check_distances(o, ex);
        if (ex.stopped) ++stopped;
        if (ex.complete.region) {
            REQUIRE(region == R);
            REQUIRE(boundary == C);
        } else {
            REQUIRE((ex.stopped || opt.mode == Mode::cutoff));
        }
        const auto rho = o.rho();
        if (ex.complete.radius) {
            ++certified;
            REQUIRE(ex.rho == rho);
            if (!rho) REQUIRE(ex.status == CounterfactualStatus::proven_absent);
        } else {
            REQUIRE(!ex.rho);
            REQUIRE(ex.status == CounterfactualStatus::unknown);
        }
        if (ex.complete.tied_minima) REQUIRE(as_set(ex.minimal) == o.minimal());
        if (ex.status == CounterfactualStatus::found) REQUIRE(as_set(ex.minimal) == o.minimal());
        // A budget at least the full work changes nothing.
        if (opt.max_expanded && *opt.max_expanded >= full && !opt.max_depth) REQUIRE(!ex.stopped);
    }
    // The random budgets exercise both sides.
    CHECK(certified > 300);
    CHECK(stopped > 300);
}

TEST_CASE("threads and batch sizes never change a result, budgets included", "[crosscheck]") {
    std::mt19937_64 rng(31337);
    for (int iteration = 0; iteration < 400; ++iteration) {
        const Case c = random_case(rng);
        SearchOptions one;
        one.mode = static_cast<Mode>(iteration % 2);  // exact, cutoff
        if (iteration % 3 == 0) one.max_expanded = std::uniform_int_distribution<std::uint64_t>(1, c.space.size)(rng);
        if (iteration % 5 == 0) one.max_distance = std::uniform_int_distribution<Distance>(0, 4)(rng);
        SearchOptions many = one;
        many.jobs = 2;
        many.batch_size = 2;  // small chunks, so even small layers are split across threads
        INFO("iteration " << iteration);
        FunctionPolicy p1([&](StateIndex s) { return c.actions[s]; });
        FunctionPolicy p2([&](StateIndex s) { return c.actions[s]; });
        const Explanation a = explain(c.space, p1, c.seed, one);
        const Explanation b = explain(c.space, p2, c.seed, many);
        REQUIRE(a.region.to_vector() == b.region.to_vector());
        REQUIRE(as_set(a.boundary) == as_set(b.boundary));
        REQUIRE(as_set(a.minimal) == as_set(b.minimal));
        REQUIRE(a.rho == b.rho);
        REQUIRE(a.status == b.status);
        REQUIRE(a.stopped == b.stopped);
        REQUIRE(a.stats.visited == b.stats.visited);
        REQUIRE(a.stats.opened == b.stats.opened);
        REQUIRE((a.complete.region == b.complete.region && a.complete.radius == b.complete.radius &&
                 a.complete.tied_minima == b.complete.tied_minima));
    }
}
