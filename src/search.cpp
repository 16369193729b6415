// The search visits states in order of metric distance from the seed, with a
// bucket (Dial) queue; with all weights 1 this is exactly breadth-first search.
//
// Why metric order certifies minimal counterfactuals: in a product space with
// these metrics every geodesic from s0 is a chain of unit perturbations whose
// distances strictly increase, so every state closer than the nearest
// counterfactual is reachable from s0 through states of the seed action. Once
// every bucket below distance B is exhausted (and nothing below B was cut off by
// a bound), every state at distance < B up to rho has been opened.
#include "rrcf/search.hpp"

#include <algorithm>
#include <chrono>
#include <limits>
#include <stdexcept>
#include <unordered_set>

namespace rrcf {

const char* to_string(Mode mode) {
    switch (mode) {
        case Mode::exact: return "exact";
        case Mode::cutoff: return "cutoff";
        case Mode::radius: return "radius";
    }
    return "?";
}

const char* to_string(CounterfactualStatus status) {
    switch (status) {
        case CounterfactualStatus::found: return "found";
        case CounterfactualStatus::proven_absent: return "proven_absent";
        case CounterfactualStatus::unknown: return "unknown";
    }
    return "?";
}

namespace {

constexpr Distance kInfinity = std::numeric_limits<Distance>::max();

// A bitset over the state index when it fits comfortably, a hash set otherwise.
class VisitedSet {
public:
    explicit VisitedSet(StateIndex space_size) : dense_(space_size <= kDenseLimit) {
        if (dense_) bits_.assign(space_size / 64 + 1, 0);
    }
    bool contains(StateIndex s) const {
        return dense_ ? (bits_[s >> 6] >> (s & 63)) & 1 : hashed_.count(s) != 0;
    }
    void insert(StateIndex s) {
        if (dense_) bits_[s >> 6] |= std::uint64_t{1} << (s & 63);
        else hashed_.insert(s);
    }

private:
    static constexpr StateIndex kDenseLimit = StateIndex{1} << 34;  // 2 GiB of bits at most
    bool dense_;
    std::vector<std::uint64_t> bits_;
    std::unordered_set<StateIndex> hashed_;
};

struct Entry {
    StateIndex state;
    std::uint32_t hops;
};

// Dial's queue: entries always lie within [current, current + max_step], so a
// ring of max_step + 1 buckets holds each distance in its own slot.
class BucketQueue {
public:
    explicit BucketQueue(Distance max_step) : ring_(max_step + 1) {}
    void push(Distance d, Entry e) {
        ring_[d % ring_.size()].push_back(e);
        ++size_;
    }
    // Moves `current` to the nearest non-empty bucket; false when all are empty.
    bool advance(Distance& current) const {
        if (size_ == 0) return false;
        while (ring_[current % ring_.size()].empty()) ++current;
        return true;
    }
    std::vector<Entry> take(Distance current) {
        std::vector<Entry> layer;
        layer.swap(ring_[current % ring_.size()]);
        size_ -= layer.size();
        return layer;
    }

private:
    std::vector<std::vector<Entry>> ring_;
    std::size_t size_ = 0;
};

}  // namespace

Explanation explain(const Space& space, Policy& policy, StateIndex seed, const SearchOptions& opt) {
    if (seed >= space.size) throw std::invalid_argument("the seed state is outside the space");
    if (opt.mode == Mode::radius && !opt.max_distance)
        throw std::invalid_argument("radius mode needs a maximum distance");
    if ((opt.max_expanded && *opt.max_expanded == 0) ||
        (opt.max_policy_queries && *opt.max_policy_queries == 0))
        throw std::invalid_argument("budgets must allow at least the seed state");
    const auto started = std::chrono::steady_clock::now();

    Explanation ex;
    ex.mode = opt.mode;
    ex.seed = seed;
    SearchStats& stats = ex.stats;

    const Positions seed_pos = positions_of(space, seed);
    VisitedSet visited(space.size);
    BucketQueue queue(std::max<Distance>(max_step(space), 1));
    visited.insert(seed);
    queue.push(0, {seed, 0});
    stats.visited = 1;

    std::optional<Distance> nearest;       // distance of the nearest counterfactual met
    Distance cut_below = kInfinity;        // smallest distance of a state a bound cut off
    bool truncated = false;                // something reachable was left unexplored
    Distance settled_below = kInfinity;    // every state closer than this was opened
    Distance current = 0;
    const std::size_t batch = std::max<std::size_t>(opt.batch_size, 1);
    std::vector<StateIndex> states;
    std::vector<ActionId> actions;

    auto expand = [&](StateIndex s, std::uint32_t hops) {
        const Distance ds = distance(space, seed, s);
        for_each_neighbour(space, s, [&](StateIndex t) {
            if (visited.contains(t)) return;
            // d(s0,t) differs from d(s0,s) in one factor only.
            Distance dt = ds;
            for (std::size_t j = 0; j < space.factors.size(); ++j) {
                const std::uint64_t ps = position(space, s, j), pt = position(space, t, j);
                if (ps != pt) {
                    dt = ds - factor_distance(space, j, seed_pos[j], ps) +
                         factor_distance(space, j, seed_pos[j], pt);
                    break;
                }
            }
            const bool beyond_distance = opt.max_distance && dt > *opt.max_distance;
            const bool beyond_depth = opt.max_depth && hops + 1ull > *opt.max_depth;
            if (beyond_distance || beyond_depth) {
                cut_below = std::min(cut_below, dt);
                truncated = true;
                // In radius mode the ball is the question asked, not a budget.
                if (!ex.stopped && (beyond_depth || opt.mode != Mode::radius))
                    ex.stopped = beyond_depth ? "max_depth" : "max_distance";
                return;
            }
            if (opt.mode == Mode::cutoff && nearest && dt > *nearest) {
                truncated = true;  // Algorithm 2 never enqueues beyond the nearest distance
                return;
            }
            visited.insert(t);
            ++stats.visited;
            queue.push(std::max(dt, current), {t, hops + 1});
        });
    };

    bool have_seed_action = false;
    std::optional<std::string> budget_stop;
    while (!budget_stop && queue.advance(current)) {
        if (opt.mode == Mode::cutoff && nearest && current > *nearest) {
            truncated = true;  // the remaining entries all lie beyond rho
            settled_below = current;
            break;
        }
        const std::vector<Entry> layer = queue.take(current);
        for (std::size_t i = 0; i < layer.size();) {
            std::size_t n = std::min(batch, layer.size() - i);
            if (opt.max_expanded) n = std::min<std::uint64_t>(n, *opt.max_expanded - stats.opened);
            if (n == 0) { budget_stop = "max_expanded"; break; }
            if (opt.max_policy_queries)
                n = std::min<std::uint64_t>(n, *opt.max_policy_queries - stats.policy_queries);
            if (n == 0) { budget_stop = "max_policy_queries"; break; }

            states.resize(n);
            actions.assign(n, 0);
            for (std::size_t k = 0; k < n; ++k) states[k] = layer[i + k].state;
            policy.act(states, actions);
            stats.policy_queries += n;
            if (!have_seed_action) {
                ex.seed_action = actions[0];  // the seed is alone in the first layer
                have_seed_action = true;
            }
            for (std::size_t k = 0; k < n; ++k) {
                ++stats.opened;
                const StateIndex s = states[k];
                if (actions[k] == ex.seed_action) {
                    ex.region.push_back(s);
                    expand(s, layer[i + k].hops);
                } else {
                    const Distance d = distance(space, seed, s);
                    ex.boundary.push_back({s, actions[k], d});
                    nearest = nearest ? std::min(*nearest, d) : d;
                }
            }
            i += n;
        }
        if (budget_stop) {
            truncated = true;
            settled_below = current;
        }
    }
    if (budget_stop) ex.stopped = budget_stop;
    settled_below = std::min(settled_below, cut_below);

    std::sort(ex.region.begin(), ex.region.end());
    std::sort(ex.boundary.begin(), ex.boundary.end(), [](const Counterfactual& a, const Counterfactual& b) {
        return a.distance != b.distance ? a.distance < b.distance : a.state < b.state;
    });
    ex.complete.region = ex.complete.boundary = !truncated;
    if (nearest) {
        for (const Counterfactual& c : ex.boundary)
            if (c.distance == *nearest) ex.minimal.push_back(c);
        ex.complete.radius = *nearest <= settled_below;
        ex.complete.tied_minima = *nearest < settled_below;
        if (ex.complete.radius) ex.rho = *nearest;
        ex.status = ex.complete.radius && ex.complete.tied_minima ? CounterfactualStatus::found
                                                                  : CounterfactualStatus::unknown;
    } else if (!truncated) {
        // The region is closed under perturbation, so it is the whole (unfrozen) space.
        ex.status = CounterfactualStatus::proven_absent;
        ex.complete.radius = ex.complete.tied_minima = true;
    }
    stats.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    return ex;
}

}  // namespace rrcf
