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

// The walk, step by step: layers in metric order (each in chunks that end where
// a count budget would be passed), then what the goals met may claim.
class MetricWalk {
public:
    MetricWalk(const Space& space, Policy& policy, const SearchOptions& opt, const Explanation& ex)
        : space_(space), policy_(policy), opt_(opt), seed_action_(ex.seed_action),
          seed_pos_(positions_of(space, ex.seed)), visited_(space.size, opt.max_memory),
          queue_(std::max<Distance>(max_step(space), 1)), batch_(std::max<std::size_t>(opt.batch_size, 1)) {
        if (opt.cf_search == CfSearch::ball) goals_.push_back({});
        for (ActionId a : opt.targets) goals_.push_back({a, {}, {}});
        visited_.insert(ex.seed);
        queue_.push(0, ex.seed);
    }

    void run(Explanation& ex) {
        Distance current = 0;
        while (queue_.advance(current) && !all_settled(current))
            if (!open_layer(current)) {
                settled_below_ = current;
                break;
            }
        claim(ex);
    }

private:
    bool wants(const Goal& g, ActionId a) const { return g.action ? a == *g.action : a != seed_action_; }
    bool all_settled(Distance current) const {
        for (const Goal& g : goals_)
            if (!g.nearest || *g.nearest >= current) return false;
        return true;
    }

    std::optional<StopReason> limit_reached() const {
        if (auto hit = interrupt_or_time(opt_, started_)) return hit;
        if (opt_.max_memory && visited_.memory_bytes() + queue_.memory_bytes() > *opt_.max_memory)
            return StopReason::memory;
        if (opt_.max_expanded && stats_.opened >= *opt_.max_expanded) return StopReason::max_expanded;
        if (opt_.max_policy_queries && stats_.policy_queries >= *opt_.max_policy_queries)
            return StopReason::max_policy_queries;
        return std::nullopt;
    }

    // Opens the layer at `current`; false when a limit stopped the walk inside it.
    bool open_layer(Distance current) {
        std::vector<std::uint64_t> layer = queue_.take(current);
        // Canonical order, so where a budget ends the layer the same part is done.
        std::sort(layer.begin(), layer.end());
        for (std::size_t done = 0; done < layer.size();) {
            if ((stats_.stopped = limit_reached())) return false;
            const std::size_t end = std::min(layer.size(), done + batch_);
            const std::size_t n = open_chunk(std::span(layer).subspan(done, end - done), current);
            done += n;
            if (done < end) {  // a count budget ended the layer here
                stats_.stopped = limit_reached();
                return false;
            }
        }
        return true;
    }

    // Opens the chunk's states up to where a count budget would be passed; returns how many.
    std::size_t open_chunk(std::span<const std::uint64_t> chunk, Distance current) {
        const std::uint64_t open_left = opt_.max_expanded ? *opt_.max_expanded - stats_.opened : kNever;
        const std::uint64_t ask_left =
            opt_.max_policy_queries ? *opt_.max_policy_queries - stats_.policy_queries : kNever;
        std::size_t n = 0;
        ask_.clear();
        for (; n < chunk.size() && n < open_left; ++n) {
            const StateIndex s = chunk[n];
            const bool valid = !opt_.validity || opt_.validity->valid(s);
            if (valid && ask_.size() >= ask_left) break;
            if (valid)
                ask_.push_back(s);
            else
                ++stats_.invalid;
        }
        actions_.assign(ask_.size(), 0);
        policy_.act(ask_, actions_);
        stats_.policy_queries += ask_.size();
        stats_.opened += n;
        for (std::size_t k = 0; k < ask_.size(); ++k)
            for (Goal& g : goals_)
                if (wants(g, actions_[k]) && (!g.nearest || *g.nearest == current)) {
                    g.nearest = current;
                    g.states.push_back({ask_[k], actions_[k], current});
                }
        for (std::size_t k = 0; k < n; ++k) enqueue_neighbours(chunk[k], current);
        return n;
    }

    void enqueue_neighbours(StateIndex s, Distance current) {
        for_each_neighbour(space_, s, [&](StateIndex t, std::size_t j, std::uint64_t p, std::uint64_t q) {
            if (visited_.contains(t)) return;
            const Distance dt =
                current - factor_distance(space_, j, seed_pos_[j], p) + factor_distance(space_, j, seed_pos_[j], q);
            if (opt_.max_distance && dt > *opt_.max_distance) {
                cut_ = true;
                return;
            }
            visited_.insert(t);
            queue_.push(std::max(dt, current), t);
        });
    }

    // The minimal counterfactuals (ball) and the targets, with what each may claim.
    void claim(Explanation& ex) {
        const bool whole_space = settled_below_ == kNever && !cut_;
        auto certified = [&](const Goal& g) { return g.nearest && *g.nearest < settled_below_; };
        auto by_state = [](const Counterfactual& a, const Counterfactual& b) { return a.state < b.state; };
        std::size_t k = 0;
        if (opt_.cf_search == CfSearch::ball) {
            Goal& g = goals_[k++];
            std::sort(g.states.begin(), g.states.end(), by_state);
            ex.minimal = g.states;
            ex.rho.reset();
            ex.complete.radius = g.nearest ? *g.nearest <= settled_below_ : whole_space;
            ex.complete.tied_minima = g.nearest ? certified(g) : whole_space;
            if (certified(g)) ex.rho = g.nearest;
            ex.status = certified(g)                ? CounterfactualStatus::found
                        : !g.nearest && whole_space ? CounterfactualStatus::proven_absent
                                                    : CounterfactualStatus::unknown;
            ex.metric_minimal = ex.status != CounterfactualStatus::unknown;
        }
        for (; k < goals_.size(); ++k) {
            Goal& g = goals_[k];
            TargetResult t;
            t.action = *g.action;
            std::sort(g.states.begin(), g.states.end(), by_state);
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
        if (!stats_.stopped && cut_) stats_.stopped = StopReason::max_distance;
        // A budget that stopped the walk stopped the explanation too; the ball of --max-distance is the question asked.
        if (!ex.stopped && stats_.stopped && *stats_.stopped != StopReason::max_distance) ex.stopped = stats_.stopped;
        stats_.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
        ex.walk = stats_;
    }

    const Space& space_;
    Policy& policy_;
    const SearchOptions& opt_;
    const ActionId seed_action_;
    const Positions seed_pos_;
    const std::chrono::steady_clock::time_point started_ = std::chrono::steady_clock::now();
    std::vector<Goal> goals_;
    WalkStats stats_;
    VisitedSet visited_;
    BucketQueue queue_;
    const std::size_t batch_;
    bool cut_ = false;  // max_distance left states out
    Distance settled_below_ = kNever;
    std::vector<StateIndex> ask_;
    std::vector<ActionId> actions_;
};

}  // namespace

void walk_by_metric(const Space& space, Policy& policy, const SearchOptions& opt, Explanation& ex) {
    if (opt.cf_search != CfSearch::ball && opt.targets.empty()) return;
    MetricWalk(space, policy, opt, ex).run(ex);
}

}  // namespace rrcf
