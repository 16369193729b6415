// The search against the definitions, set by set, on many random small spaces
// (mixed kinds, weights, frozen factors, every metric) and random policies.
#include <catch2/catch.hpp>

#include "helpers.hpp"
#include "oracle.hpp"
#include "random_case.hpp"
#include "rrcf/checkpoint.hpp"
#include "rrcf/output.hpp"
#include "rrcf/search.hpp"
#include "same_explanation.hpp"

using namespace rrcf;
using namespace rrcf::test;

namespace {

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

// With one count budget (and no invalid states), the flags are exactly what the
// states the search opened prove (Oracle::proof): true where provable, false
// elsewhere; a count stop spends the whole budget.
void require_budget_outcome(const Oracle& o, const std::set<StateIndex>& R, const std::set<StateIndex>& C,
                            const SearchOptions& opt, const Explanation& ex) {
    std::set<StateIndex> opened = states_of(ex.region), reachable = R;
    for (const Counterfactual& c : ex.boundary) opened.insert(c.state);
    reachable.insert(C.begin(), C.end());
    if (opt.mode == Mode::cutoff && o.rho())  // cutoff settles nothing beyond rho, by design
        std::erase_if(reachable, [&](StateIndex s) { return o.dist(o.seed, s) > *o.rho(); });
    REQUIRE(ex.stats.opened == opened.size());
    if (ex.stopped == StopReason::max_expanded) REQUIRE(ex.stats.opened == *opt.max_expanded);
    if (ex.stopped == StopReason::max_policy_queries) REQUIRE(ex.stats.policy_queries == *opt.max_policy_queries);
    const Oracle::Proof p = o.proof(opened, reachable);
    REQUIRE(ex.complete.radius == p.radius);
    REQUIRE(ex.complete.tied_minima == p.tied);
    if (opt.mode == Mode::exact) {
        REQUIRE(ex.complete.region == !ex.stopped);
        REQUIRE(ex.complete.boundary == !ex.stopped);
    }
    REQUIRE(ex.rho == (p.radius ? p.found : std::nullopt));
    const auto status = p.radius && p.tied
                            ? (p.found ? CounterfactualStatus::found : CounterfactualStatus::proven_absent)
                            : CounterfactualStatus::unknown;
    REQUIRE(ex.status == status);
    REQUIRE(ex.metric_minimal == (status != CounterfactualStatus::unknown));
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
        REQUIRE(states_of(ex.region) == R);
        REQUIRE(states_of(ex.boundary) == C);
        REQUIRE(states_of(ex.minimal) == o.minimal());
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
        REQUIRE(states_of(ex.region) == partial);
        REQUIRE(states_of(ex.minimal) == o.minimal());
        REQUIRE(states_of(ex.boundary) == o.minimal());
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
        REQUIRE(states_of(ex.region) == Rb);
        REQUIRE(states_of(ex.boundary) == Cb);
        const auto rho = o.rho();
        if (rho && *rho <= *opt.max_distance) {
            REQUIRE(ex.status == CounterfactualStatus::found);
            REQUIRE(ex.rho == rho);
            REQUIRE(states_of(ex.minimal) == o.minimal());
        } else {
            REQUIRE(!ex.rho);
            REQUIRE(ex.status == (!rho && states_of(ex.region) == o.region() ? CounterfactualStatus::proven_absent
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
            default:
                opt.max_expanded = budget();
                opt.max_depth = budget();
                opt.batch_size = 3;
        }
        INFO("iteration " << iteration);
        std::set<StateIndex> asked;
        const Explanation ex = run(c, opt, &asked);
        if (opt.max_expanded) REQUIRE(ex.stats.opened <= *opt.max_expanded);
        if (opt.max_policy_queries) REQUIRE(ex.stats.policy_queries <= *opt.max_policy_queries);
        const auto region = states_of(ex.region);
        const auto boundary = states_of(ex.boundary);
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
        if (ex.complete.tied_minima) REQUIRE(states_of(ex.minimal) == o.minimal());
        if (ex.status == CounterfactualStatus::found) REQUIRE(states_of(ex.minimal) == o.minimal());
        // A budget at least the full work changes nothing.
        if (opt.max_expanded && *opt.max_expanded >= full && !opt.max_depth) REQUIRE(!ex.stopped);
        if (iteration % 4 < 2) require_budget_outcome(o, R, C, opt, ex);  // the other side: true where provable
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
        REQUIRE(states_of(a.boundary) == states_of(b.boundary));
        REQUIRE(states_of(a.minimal) == states_of(b.minimal));
        REQUIRE(a.rho == b.rho);
        REQUIRE(a.status == b.status);
        REQUIRE(a.stopped == b.stopped);
        REQUIRE(a.stats.visited == b.stats.visited);
        REQUIRE(a.stats.opened == b.stats.opened);
        REQUIRE((a.complete.region == b.complete.region && a.complete.radius == b.complete.radius &&
                 a.complete.tied_minima == b.complete.tied_minima));
    }
}

TEST_CASE("a resumed search ends with exactly the uninterrupted result", "[crosscheck][checkpoint]") {
    std::mt19937_64 rng(8);
    const std::string dir = temp_dir();
    int chained = 0;
    for (int iteration = 0; iteration < 600; ++iteration) {
        const Case c = random_case(rng);
        SearchOptions base;
        base.mode = static_cast<Mode>(iteration % 3);
        if (base.mode == Mode::radius || iteration % 7 == 0)
            base.max_distance = std::uniform_int_distribution<Distance>(0, 4)(rng);
        if (iteration % 11 == 0) base.max_depth = std::uniform_int_distribution<std::uint64_t>(0, 4)(rng);
        base.batch_size = std::uniform_int_distribution<std::size_t>(1, 4)(rng);
        base.jobs = iteration % 4 == 3 ? 2 : 1;
        INFO("iteration " << iteration);
        FunctionPolicy p0([&](StateIndex s) { return c.actions[s]; });
        const Explanation whole = explain(c.space, p0, c.seed, base);

        // Stop by growing count budgets, each resume going on from the last stop;
        // every other iteration through a checkpoint file.
        SearchOptions opt = base;
        opt.keep_continuation = true;
        const std::uint64_t first = std::uniform_int_distribution<std::uint64_t>(1, whole.stats.opened + 1)(rng);
        (iteration % 2 ? opt.max_expanded : opt.max_policy_queries) = first;
        FunctionPolicy p1([&](StateIndex s) { return c.actions[s]; });
        Explanation ex = explain(c.space, p1, c.seed, opt);
        std::uint64_t asked = p1.calls;
        for (int step = 0; ex.continuation; ++step) {
            REQUIRE(step < 1000);
            Continuation from = std::move(*ex.continuation);
            if (iteration % 2) {
                const std::string path = dir + "/c" + std::to_string(iteration);
                CheckpointKey key;
                key.seed = c.seed;
                key.mode = to_string(base.mode);
                key.max_distance = base.max_distance;
                key.max_depth = base.max_depth;
                write_checkpoint(path, key, from, true);
                from = read_checkpoint(path, key);
            }
            const std::uint64_t grown = ex.stats.opened + std::uniform_int_distribution<std::uint64_t>(0, 3)(rng);
            if (opt.max_expanded) opt.max_expanded = std::max<std::uint64_t>(grown, 1);
            if (opt.max_policy_queries) opt.max_policy_queries = std::max<std::uint64_t>(grown, 1);
            // At that budget the uninterrupted search stops in the same place.
            SearchOptions direct = opt;
            direct.keep_continuation = false;
            FunctionPolicy pd([&](StateIndex s) { return c.actions[s]; });
            const Explanation expected = explain(c.space, pd, c.seed, direct);
            FunctionPolicy p2([&](StateIndex s) { return c.actions[s]; });
            ex = resume(c.space, p2, from, opt);
            asked += p2.calls;
            require_same(ex, expected);
            ++chained;
        }
        REQUIRE(asked == ex.stats.policy_queries);  // no state asked twice over all the runs
        if (!ex.stopped || *ex.stopped == StopReason::max_distance || *ex.stopped == StopReason::max_depth)
            require_same(ex, whole);
    }
    CHECK(chained > 500);
}

TEST_CASE("time, memory and interrupt stops resume to the uninterrupted result", "[crosscheck][checkpoint]") {
    std::mt19937_64 rng(9);
    for (int iteration = 0; iteration < 300; ++iteration) {
        const Case c = random_case(rng);
        SearchOptions base;
        base.mode = static_cast<Mode>(iteration % 2);
        base.batch_size = 2;
        INFO("iteration " << iteration);
        FunctionPolicy p0([&](StateIndex s) { return c.actions[s]; });
        const Explanation whole = explain(c.space, p0, c.seed, base);

        SearchOptions opt = base;
        opt.keep_continuation = true;
        std::atomic<bool> interrupt{false};
        const std::uint64_t after = std::uniform_int_distribution<std::uint64_t>(1, whole.stats.opened)(rng);
        switch (iteration % 3) {
            case 0: opt.max_memory = 1; break;  // stops at the first check
            case 1: opt.time_limit_s = 0; break;
            default: opt.interrupt = &interrupt;
        }
        std::uint64_t calls = 0;
        FunctionPolicy p1([&](StateIndex s) {
            if (++calls >= after) interrupt = true;
            return c.actions[s];
        });
        const Explanation stopped = explain(c.space, p1, c.seed, opt);
        if (!stopped.stopped) {  // an interrupt after the last query
            require_same(stopped, whole);
            continue;
        }
        REQUIRE(stopped.continuation);
        FunctionPolicy p2([&](StateIndex s) { return c.actions[s]; });
        const Explanation ex = resume(c.space, p2, *stopped.continuation, base);
        REQUIRE(p1.calls + p2.calls == whole.stats.policy_queries);
        require_same(ex, whole);
    }
}

TEST_CASE("a continuation resumes under a budget that changes the visited set's kind", "[checkpoint][crosscheck]") {
    // 2^20 states: a 128 KiB visited bitset, which a 200 KiB budget refuses (more
    // than half of it), so the search keeps a hash set; the small regions of a
    // scattered policy keep everything else far below the budget.
    const Space space = make_space({numeric("x", 0, 1023), numeric("y", 0, 1023)}, Metric::hybrid);
    FunctionPolicy policy([](StateIndex s) { return static_cast<ActionId>((s * 0x9E3779B97F4A7C15ull) >> 63); });
    const std::uint64_t small = 200 << 10;
    int larger = 0;
    for (StateIndex seed = 0; seed < 40000; seed += 997) {
        INFO("seed " << seed);
        const Explanation whole = explain(space, policy, seed, {});
        REQUIRE(!whole.stopped);
        larger += whole.stats.opened > 10;
        for (const bool shrink : {true, false}) {  // dense then hashed, hashed then dense
            SearchOptions first;
            first.max_expanded = 2;
            first.keep_continuation = true;
            if (!shrink) first.max_memory = small;
            const Explanation stopped = explain(space, policy, seed, first);
            REQUIRE(stopped.continuation);
            REQUIRE(stopped.continuation->visited_dense == shrink);
            SearchOptions rest;
            if (shrink) rest.max_memory = small;
            require_same(resume(space, policy, *stopped.continuation, rest), whole);
        }
    }
    CHECK(larger > 5);
}

TEST_CASE("a continuation for another search is refused", "[checkpoint]") {
    Space space = make_space({numeric("x", 0, 9), numeric("y", 0, 9)}, Metric::hybrid);
    FunctionPolicy policy([](StateIndex s) { return s == 99 ? 1 : 0; });
    SearchOptions opt;
    opt.max_expanded = 3;
    opt.keep_continuation = true;
    const Explanation ex = explain(space, policy, 0, opt);
    REQUIRE(ex.continuation);
    SearchOptions cutoff;
    cutoff.mode = Mode::cutoff;
    REQUIRE_THROWS_AS(resume(space, policy, *ex.continuation, cutoff), std::invalid_argument);
    SearchOptions bounded;
    bounded.max_distance = 3;
    REQUIRE_THROWS_AS(resume(space, policy, *ex.continuation, bounded), std::invalid_argument);
    Space bigger = make_space({numeric("x", 0, 10), numeric("y", 0, 9)}, Metric::hybrid);
    REQUIRE_THROWS_AS(resume(bigger, policy, *ex.continuation, {}), std::invalid_argument);

    const std::string path = temp_dir() + "/c";
    CheckpointKey key;
    key.mode = "exact";
    write_checkpoint(path, key, *ex.continuation, false);
    CheckpointKey other = key;
    other.seed = 5;
    REQUIRE_THROWS_WITH(read_checkpoint(path, other), Catch::Contains("another seed state"));
    other = key;
    other.policy_sha256 = "ab";
    REQUIRE_THROWS_WITH(read_checkpoint(path, other), Catch::Contains("policy file differs"));
    // One flipped bit anywhere after the magic line is refused: the header's
    // seed action as much as the body.
    const std::string good = read_text_file(path, "");
    const std::size_t after_magic = good.find('\n') + 1;
    std::size_t refused = 0;
    for (std::size_t i = after_magic; i < good.size(); ++i) {
        std::string bytes = good;
        bytes[i] = static_cast<char>(bytes[i] ^ (1 << (i % 8)));
        std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
        try {
            read_checkpoint(path, key);
        } catch (const std::runtime_error&) {
            ++refused;
        }
    }
    CHECK(refused == good.size() - after_magic);
    std::string bytes = good;
    bytes[good.find("\"seed_action\":") + 14] ^= 1;
    std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
    REQUIRE_THROWS_WITH(read_checkpoint(path, key), Catch::Contains("checksum"));
    std::ofstream(path, std::ios::binary | std::ios::trunc) << "rrcf.checkpoint/2\nsha256:0\n{}";
    REQUIRE_THROWS_WITH(read_checkpoint(path, key), Catch::Contains("damaged"));
    std::ofstream(path, std::ios::binary | std::ios::trunc) << "hello";
    REQUIRE_THROWS_WITH(read_checkpoint(path, key), Catch::Contains("not an rrcf checkpoint"));
}
