// A Dial walk from the seed over every state, valid or not, in order of metric
// distance: in a product space every state is reached by a geodesic of unit
// perturbations with increasing distance, so the walk meets each state at its
// own distance. Invalid states are passed through, never asked. The walk ends
// once every goal (another action than the seed's, each target) is found and
// its distance finished, or when the space, the bounds or a budget end it.
#include "core/metric_walk.hpp"

#include <chrono>
#include <limits>

#include "core/frontier.hpp"

namespace rrcf {

namespace {

constexpr Distance kNever = std::numeric_limits<Distance>::max();

struct Goal {
    std::optional<ActionId> action;  // nullopt: any action but the seed's
    std::optional<Distance> nearest;
    std::vector<Counterfactual> states;
};

}  // namespace

void walk_by_metric(const Space& space, Policy& policy, const SearchOptions& opt, Explanation& ex) {
    const bool ball = opt.cf_search == CfSearch::ball;
    if (!ball && opt.targets.empty()) return;
    const auto started = std::chrono::steady_clock::now();
    std::vector<Goal> goals;
    if (ball) goals.push_back({});
    for (ActionId a : opt.targets) goals.push_back({a, {}, {}});
    auto wants = [&](const Goal& g, ActionId a) { return g.action ? a == *g.action : a != ex.seed_action; };

    WalkStats stats;
    const Positions seed_pos = positions_of(space, ex.seed);
    VisitedSet visited(space.size);
    BucketQueue queue(std::max<Distance>(max_step(space), 1));
    visited.insert(ex.seed);
    queue.push(0, ex.seed);
    bool cut = false;  // max_distance left states out
    Distance settled_below = kNever;
    const std::size_t batch = std::max<std::size_t>(opt.batch_size, 1);
    std::vector<StateIndex> ask;
    std::vector<ActionId> actions;

    auto limit_reached = [&]() -> std::optional<StopReason> {
        if (auto hit = interrupt_or_time(opt, started)) return hit;
        if (opt.max_memory && visited.memory_bytes() + queue.memory_bytes() > *opt.max_memory)
            return StopReason::memory;
        if (opt.max_expanded && stats.opened >= *opt.max_expanded) return StopReason::max_expanded;
        if (opt.max_policy_queries && stats.policy_queries >= *opt.max_policy_queries)
            return StopReason::max_policy_queries;
        return std::nullopt;
    };
    auto all_settled = [&](Distance current) {
        for (const Goal& g : goals)
            if (!g.nearest || *g.nearest >= current) return false;
        return true;
    };

    Distance current = 0;
    while (queue.advance(current)) {
        if (all_settled(current)) break;
        std::vector<std::uint64_t> layer = queue.take(current);
        // Canonical order, so where a budget ends the layer the same part is done.
        std::sort(layer.begin(), layer.end());
        bool stop = false;
        for (std::size_t done = 0; done < layer.size() && !stop;) {
            if ((stats.stopped = limit_reached())) {
                stop = true;
                break;
            }
            // A chunk of states to open, ending where a count budget would be passed.
            const std::uint64_t open_left = opt.max_expanded ? *opt.max_expanded - stats.opened : kNever;
            const std::uint64_t ask_left =
                opt.max_policy_queries ? *opt.max_policy_queries - stats.policy_queries : kNever;
            const std::size_t end = std::min(layer.size(), done + batch);
            std::size_t n = 0;
            ask.clear();
            for (; done + n < end && n < open_left; ++n) {
                const StateIndex s = layer[done + n];
                const bool valid = !opt.validity || opt.validity->valid(s);
                if (valid && ask.size() >= ask_left) break;
                if (valid)
                    ask.push_back(s);
                else
                    ++stats.invalid;
            }
            actions.assign(ask.size(), 0);
            policy.act(ask, actions);
            stats.policy_queries += ask.size();
            stats.opened += n;
            for (std::size_t k = 0; k < ask.size(); ++k)
                for (Goal& g : goals)
                    if (wants(g, actions[k]) && (!g.nearest || *g.nearest == current)) {
                        g.nearest = current;
                        g.states.push_back({ask[k], actions[k], current});
                    }
            for (std::size_t k = done; k < done + n; ++k)
                for_each_neighbour(space, layer[k], [&](StateIndex t, std::size_t j, std::uint64_t p, std::uint64_t q) {
                    if (visited.contains(t)) return;
                    const Distance dt =
                        current - factor_distance(space, j, seed_pos[j], p) + factor_distance(space, j, seed_pos[j], q);
                    if (opt.max_distance && dt > *opt.max_distance) {
                        cut = true;
                        return;
                    }
                    visited.insert(t);
                    queue.push(std::max(dt, current), t);
                });
            done += n;
            if (done < end) {  // a count budget ended the layer here
                stats.stopped = limit_reached();
                stop = true;
            }
        }
        if (stop) {
            settled_below = current;
            break;
        }
    }

    const bool whole_space = settled_below == kNever && !cut;
    auto certified = [&](const Goal& g) { return g.nearest && *g.nearest < settled_below; };
    std::size_t k = 0;
    if (ball) {
        Goal& g = goals[k++];
        std::sort(g.states.begin(), g.states.end(), [](const auto& a, const auto& b) { return a.state < b.state; });
        ex.minimal = g.states;
        ex.rho.reset();
        ex.complete.radius = g.nearest ? *g.nearest <= settled_below : whole_space;
        ex.complete.tied_minima = g.nearest ? certified(g) : whole_space;
        if (certified(g)) ex.rho = g.nearest;
        ex.status = certified(g)                ? CounterfactualStatus::found
                    : !g.nearest && whole_space ? CounterfactualStatus::proven_absent
                                                : CounterfactualStatus::unknown;
        ex.metric_minimal = ex.status != CounterfactualStatus::unknown;
    }
    for (; k < goals.size(); ++k) {
        Goal& g = goals[k];
        TargetResult t;
        t.action = *g.action;
        std::sort(g.states.begin(), g.states.end(), [](const auto& a, const auto& b) { return a.state < b.state; });
        if (certified(g)) {
            t.status = TargetStatus::found;
            t.distance = g.nearest;
        } else {
            t.status = g.nearest     ? TargetStatus::unknown
                       : whole_space ? TargetStatus::proven_absent
                                     : TargetStatus::not_found;
        }
        t.states = std::move(g.states);
        ex.targets.push_back(std::move(t));
    }
    if (!stats.stopped && cut) stats.stopped = StopReason::max_distance;
    // A budget that stopped the walk stopped the explanation too; the ball of --max-distance is the question asked.
    if (!ex.stopped && stats.stopped && *stats.stopped != StopReason::max_distance) ex.stopped = stats.stopped;
    stats.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    ex.walk = stats;
}

}  // namespace rrcf
