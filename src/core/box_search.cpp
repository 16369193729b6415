// The bounds engine. A binary tree over the space, refined lazily: a node
// starts open; opening it asks the policy to prove one action for its whole
// box (a leaf), else splits it in two at the middle of its widest factor. A
// box of at most kAskBelow states is asked state by state instead, and split
// where its answers differ, so every leaf is a box of one action.
//
// The region grows leaf by leaf from the seed's: a leaf's neighbours are the
// leaves meeting its shells (the states one unit perturbation of one factor
// away), opened as the shells reach them. a0 leaves join the region whole (a
// box is connected); the parts of other leaves in a shell are the boundary,
// counted once however many shells meet them (union_size).
#include "core/box_search.hpp"

#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <tuple>

#include "core/certify.hpp"
#include "core/frontier.hpp"
#include "rrcf/box.hpp"

namespace rrcf {

namespace {

constexpr std::uint64_t kAskBelow = 64;  // a box this small is asked, not bounded: cheaper than its bounds
constexpr ActionId kOpen = -2;           // a node not yet opened
constexpr std::uint32_t kNoChild = 0;    // the root is never a child
// auto's trial: after this many bounds, the boxes must have proved this many
// states a bound (a bound costs about what asking a few dozen states does),
// or the queue answers instead.
constexpr std::uint64_t kTrialBounds = 2048, kTrialStatesPerBound = 256;
}  // namespace

// A boundary of at most this many states in its pieces (repeats included) is
// counted by sorting their indices; a larger one as a union of boxes.
std::uint64_t box_testing::boundary_states_sorted = std::uint64_t{1} << 23;

namespace {

struct Piece {  // part of a leaf of another action, beside the region
    Box box;
    ActionId action = 0;
};

// Thrown out of the boundary's count when a limit stops it.
struct Halted {};

// Cells of `cell` that hold a state of some box, counted by splitting the cell
// at a box's face until a box covers it (Klee's measure, by recursion);
// `check` is called on every split and may throw Halted.
template <class Check>
std::uint64_t union_size(std::vector<Box> boxes, const Box& cell, Check& check) {
    if (boxes.empty()) return 0;
    for (const Box& b : boxes)
        if (b == cell) return box_size(cell);
    check();
    const Box& b = boxes.front();
    std::size_t j = 0;
    while (b.lo[j] == cell.lo[j] && b.hi[j] == cell.hi[j]) ++j;
    const std::uint64_t cut = b.lo[j] > cell.lo[j] ? b.lo[j] - 1 : b.hi[j];  // [lo, cut] | [cut + 1, hi]
    Box left = cell, right = cell;
    left.hi[j] = cut;
    right.lo[j] = cut + 1;
    std::vector<Box> in_left, in_right;
    for (const Box& c : boxes) {
        if (intersects(c, left)) in_left.push_back(intersection(c, left));
        if (intersects(c, right)) in_right.push_back(intersection(c, right));
    }
    boxes.clear();
    boxes.shrink_to_fit();
    return union_size(std::move(in_left), left, check) + union_size(std::move(in_right), right, check);
}

// Calls f(s) for every state of the box at distance exactly `d` from `from`,
// in ascending index order; `least[j]`: the least the factors from j on add.
template <class F>
void states_at(const Space& space, const Positions& from, const Box& box, Distance d, F&& f) {
    const std::size_t k = box.lo.size();
    std::vector<Distance> least(k + 1, 0);
    for (std::size_t j = k; j-- > 0;) {
        Box one = box_of(space, 0);  // factor j's range alone, the seed elsewhere
        for (std::size_t i = 0; i < k; ++i) one.lo[i] = one.hi[i] = from[i];
        one.lo[j] = box.lo[j], one.hi[j] = box.hi[j];
        least[j] = least[j + 1] + box_distance(space, from, one);
    }
    Positions p(k);
    const auto go = [&](auto&& self, std::size_t j, Distance left) -> void {
        if (j == k) {
            if (left == 0) f(state_index(space, p));
            return;
        }
        if (left < least[j]) return;
        for (std::uint64_t q = box.lo[j]; q <= box.hi[j]; ++q) {
            const Distance t = factor_distance(space, j, from[j], q);
            if (t > left) continue;
            p[j] = q;
            self(self, j + 1, left - t);
        }
    };
    go(go, 0, d);
}

class BoxSearch {
public:
    BoxSearch(const Space& space, Policy& policy, StateIndex seed, const SearchOptions& opt, bool trial)
        : space_(space), policy_(policy), opt_(opt), trial_(trial), seed_(positions_of(space, seed)),
          started_(std::chrono::steady_clock::now()) {
        ex_.mode = Mode::exact;
        ex_.seed = seed;
        ex_.cf_search = opt.cf_search;
        ex_.region = StateSet(space.size);
        add_node(reachable_box());
    }

    std::optional<Explanation> run() {
        ex_.seed_action = ask_one(ex_.seed);
        grow_region();
        if (unprofitable_) return std::nullopt;
        if (!ex_.stopped) count_boundary();
        keep_region();  // what it reached, when stopped
        const bool cut = ex_.stopped.has_value();
        certify(ex_, {cut ? std::nullopt : nearest_, cut ? 0 : ~Distance{0}, cut, std::nullopt});
        ex_.stats.elapsed_s = seconds();
        return std::move(ex_);
    }

private:
    struct Node {
        std::uint32_t child = kNoChild;  // the first of two (split), else kNoChild
        ActionId action = kOpen;         // a leaf's action; kOpen for an open or split node
    };

    std::size_t factors() const { return space_.factors.size(); }
    // What unit perturbations can reach: the space, a frozen factor at the seed's value.
    Box reachable_box() const {
        Box b = whole_space(space_);
        for (std::size_t j = 0; j < factors(); ++j)
            if (!perturbable(space_.factors[j])) b.lo[j] = b.hi[j] = seed_[j];
        return b;
    }
    Box box(std::uint32_t n) const {
        const std::size_t k = factors();
        const auto at = ranges_.begin() + static_cast<std::ptrdiff_t>(2 * k * n);
        return {Positions(at, at + static_cast<std::ptrdiff_t>(k)), Positions(at + static_cast<std::ptrdiff_t>(k), at + static_cast<std::ptrdiff_t>(2 * k))};
    }
    // Whether node n's box meets q, read in place (the search's hottest test).
    bool meets(std::uint32_t n, const Box& q) const {
        const std::size_t k = factors();
        const std::uint64_t* lo = ranges_.data() + 2 * k * n;
        const std::uint64_t* hi = lo + k;
        for (std::size_t j = 0; j < k; ++j)
            if (hi[j] < q.lo[j] || q.hi[j] < lo[j]) return false;
        return true;
    }
    std::uint32_t add_node(const Box& b) {
        ranges_.insert(ranges_.end(), b.lo.begin(), b.lo.end());
        ranges_.insert(ranges_.end(), b.hi.begin(), b.hi.end());
        nodes_.push_back({});
        return static_cast<std::uint32_t>(nodes_.size() - 1);
    }
    double seconds() const {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
    }

    ActionId ask_one(StateIndex s) {
        ActionId a = 0;
        policy_.act({&s, 1}, {&a, 1});
        ++ex_.stats.policy_queries;
        return a;
    }

    // Before each node opened: the budgets, the clock, memory, a signal.
    bool stop_now() {
        if (ex_.stopped || unprofitable_) return true;
        if (opt_.max_policy_queries && ex_.stats.policy_queries >= *opt_.max_policy_queries)
            ex_.stopped = StopReason::max_policy_queries;
        return ex_.stopped || limit_reached();
    }
    // The clock, a signal, memory: what may stop the counting after the search too.
    bool limit_reached() {
        if (const auto why = interrupt_or_time(opt_, started_))
            ex_.stopped = why;
        else if (opt_.max_memory && memory_bytes() > *opt_.max_memory)
            ex_.stopped = StopReason::memory;
        return ex_.stopped.has_value();
    }
    std::uint64_t memory_bytes() const {
        return 8 * ranges_.capacity() + sizeof(Node) * nodes_.capacity() + in_region_.capacity() +
               pieces_.capacity() * (sizeof(Piece) + 16 * factors()) + ex_.region.memory_bytes();
    }

    // An open node becomes a leaf or two open children.
    void open(std::uint32_t n) {
        ++ex_.stats.visited;
        const Box b = box(n);
        const std::uint64_t size = box_size(b);
        if (size <= kAskBelow) return ask_box(n, b);
        ++ex_.stats.boxes_bounded;
        if (const auto a = policy_.box_action(b, 0)) {
            nodes_[n].action = *a;
            ++ex_.stats.boxes_certified;
            proved_states_ += size;
            return;
        }
        split(n, b);
        if (trial_ && ex_.stats.boxes_bounded >= kTrialBounds &&
            proved_states_ < kTrialStatesPerBound * ex_.stats.boxes_bounded)
            unprofitable_ = true;
    }

    std::pair<Box, Box> halves(const Box& b) const {
        std::size_t j = 0;
        for (std::size_t i = 1; i < factors(); ++i)
            if (b.hi[i] - b.lo[i] > b.hi[j] - b.lo[j]) j = i;
        Box left = b, right = b;
        left.hi[j] = b.lo[j] + (b.hi[j] - b.lo[j]) / 2;
        right.lo[j] = left.hi[j] + 1;
        return {left, right};
    }
    void split(std::uint32_t n, const Box& b) {
        const auto [left, right] = halves(b);
        const std::uint32_t first = add_node(left);
        add_node(right);
        nodes_[n].child = first;
    }

    // Every state of a small box asked at once, then split where answers differ.
    void ask_box(std::uint32_t n, const Box& b) {
        std::vector<StateIndex> states;
        for_each_state(space_, b, [&](StateIndex s) { states.push_back(s); });
        std::vector<ActionId> actions(states.size());
        policy_.act(states, actions);
        ex_.stats.policy_queries += states.size();
        settle(n, b, states, actions);
    }
    void settle(std::uint32_t n, const Box& b, const std::vector<StateIndex>& states,
                const std::vector<ActionId>& actions) {
        const auto action_at = [&](StateIndex s) {
            return actions[static_cast<std::size_t>(std::lower_bound(states.begin(), states.end(), s) - states.begin())];
        };
        const ActionId first = action_at(state_index(space_, b.lo));
        bool uniform = true;
        for_each_state(space_, b, [&](StateIndex s) { uniform = uniform && action_at(s) == first; });
        if (uniform) {
            nodes_[n].action = first;
            return;
        }
        split(n, b);
        const std::uint32_t c = nodes_[n].child;
        settle(c, box(c), states, actions);
        settle(c + 1, box(c + 1), states, actions);
    }

    // Calls leaf(n) for every leaf meeting q, opening nodes on the way.
    template <class F>
    void leaves_meeting(const Box& q, F&& leaf) {
        std::vector<std::uint32_t>& todo = todo_;  // kept: no allocation per question
        todo.assign(1, 0);
        while (!todo.empty()) {
            const std::uint32_t n = todo.back();
            todo.pop_back();
            if (!meets(n, q)) continue;
            if (nodes_[n].child == kNoChild && nodes_[n].action == kOpen) {
                if (stop_now()) return;
                open(n);
            }
            if (nodes_[n].child != kNoChild) {
                todo.push_back(nodes_[n].child + 1);
                todo.push_back(nodes_[n].child);
            } else {
                leaf(n);
            }
        }
    }

    // The states one unit perturbation of factor j away from the box.
    std::vector<Box> shells(const Box& b, std::size_t j) const {
        const std::uint64_t n = space_.factors[j].size, lo = b.lo[j], hi = b.hi[j];
        std::vector<std::pair<std::uint64_t, std::uint64_t>> ranges;
        switch (space_.metric_kinds[j]) {
            case FactorKind::numeric:
                if (lo > 0) ranges.push_back({lo - 1, lo - 1});
                if (hi + 1 < n) ranges.push_back({hi + 1, hi + 1});
                break;
            case FactorKind::categorical:
                if (lo > 0) ranges.push_back({0, lo - 1});
                if (hi + 1 < n) ranges.push_back({hi + 1, n - 1});
                break;
            case FactorKind::cyclic:
                if (hi - lo + 1 == n) break;
                ranges.push_back({hi + 1 == n ? 0 : hi + 1, hi + 1 == n ? 0 : hi + 1});
                if (const std::uint64_t down = lo == 0 ? n - 1 : lo - 1; down != ranges[0].first)
                    ranges.push_back({down, down});
                break;
        }
        std::vector<Box> out;
        for (const auto& [from, to] : ranges) {
            Box s = b;
            s.lo[j] = from, s.hi[j] = to;
            out.push_back(std::move(s));
        }
        return out;
    }

    void grow_region() {
        std::vector<std::uint32_t> queue;
        leaves_meeting(box_of(space_, ex_.seed), [&](std::uint32_t n) { join(n, queue); });
        for (std::size_t next = 0; next < queue.size() && !ex_.stopped && !unprofitable_; ++next) {
            if (opt_.max_expanded && ex_.stats.opened >= *opt_.max_expanded) {
                ex_.stopped = StopReason::max_expanded;
                break;
            }
            ++ex_.stats.opened;
            if (opt_.progress && (next & 255) == 0) opt_.progress({ex_.stats.opened, ex_.stats.visited, 0, false});
            const Box b = box(queue[next]);
            for (std::size_t j = 0; j < factors() && !ex_.stopped; ++j) {
                if (!perturbable(space_.factors[j])) continue;
                for (const Box& shell : shells(b, j))
                    leaves_meeting(shell, [&](std::uint32_t m) {
                        if (nodes_[m].action == ex_.seed_action)
                            join(m, queue);
                        else
                            pieces_.push_back({intersection(shell, box(m)), nodes_[m].action});
                    });
            }
        }
        region_leaves_ = std::move(queue);
    }
    void join(std::uint32_t n, std::vector<std::uint32_t>& queue) {
        if (in_region_.size() <= n) in_region_.resize(nodes_.size(), false);
        if (in_region_[n]) return;
        in_region_[n] = true;
        queue.push_back(n);
    }

    // The boundary's size, its nearest distance and the states there; the whole
    // list when boundary_limit allows it.
    void count_boundary() {
        for (const Piece& p : pieces_) {
            const Distance d = box_distance(space_, seed_, p.box);
            if (!nearest_ || d < *nearest_) nearest_ = d;
        }
        if (nearest_) ex_.minimal = states_of(*nearest_);
        if (!count_by_states() && !count_by_boxes()) return;
        ex_.boundary_listed = !(opt_.boundary_limit && ex_.boundary_size > *opt_.boundary_limit);
        if (ex_.boundary_listed) ex_.boundary = states_of(std::nullopt);
    }
    // Few states in the pieces (with repeats): their distinct indices.
    bool count_by_states() {
        std::uint64_t volume = 0;
        for (const Piece& p : pieces_)
            if ((volume += box_size(p.box)) > box_testing::boundary_states_sorted) return false;
        std::vector<StateIndex> states;
        states.reserve(volume);
        for (const Piece& p : pieces_) for_each_state(space_, p.box, [&](StateIndex s) { states.push_back(s); });
        std::sort(states.begin(), states.end());
        ex_.boundary_size = static_cast<std::uint64_t>(std::unique(states.begin(), states.end()) - states.begin());
        return true;
    }
    // Many: the union of the pieces' boxes; false when a limit stopped it.
    bool count_by_boxes() {
        std::vector<Box> boxes;
        for (const Piece& p : pieces_) boxes.push_back(p.box);
        std::sort(boxes.begin(), boxes.end(), [](const Box& a, const Box& b) {
            return std::tie(a.lo, a.hi) < std::tie(b.lo, b.hi);
        });
        boxes.erase(std::unique(boxes.begin(), boxes.end()), boxes.end());
        std::uint64_t splits = 0;
        auto check = [&] {
            if ((++splits & 1023) == 0 && limit_reached()) throw Halted{};
        };
        try {
            ex_.boundary_size = union_size(std::move(boxes), whole_space(space_), check);
        } catch (const Halted&) {
            return false;
        }
        return true;
    }
    // The boundary states (at distance `at`, or all), once each.
    std::vector<Counterfactual> states_of(std::optional<Distance> at) const {
        std::vector<Counterfactual> out;
        for (const Piece& p : pieces_) {
            const auto add = [&](StateIndex s) { out.push_back({s, p.action, distance(space_, ex_.seed, s)}); };
            if (at)
                states_at(space_, seed_, p.box, *at, add);
            else
                for_each_state(space_, p.box, add);
        }
        std::sort(out.begin(), out.end(), [](const Counterfactual& a, const Counterfactual& b) {
            return std::tie(a.distance, a.state) < std::tie(b.distance, b.state);
        });
        out.erase(std::unique(out.begin(), out.end(),
                              [](const Counterfactual& a, const Counterfactual& b) { return a.state == b.state; }),
                  out.end());
        return out;
    }

    // The region as states when it is small enough to hold, else as its boxes.
    void keep_region() {
        std::uint64_t size = 0;
        for (const std::uint32_t n : region_leaves_) size += box_size(box(n));
        if (size <= kRegionStatesKept) {
            for (const std::uint32_t n : region_leaves_)
                for_each_state(space_, box(n), [&](StateIndex s) { ex_.region.insert(s); });
            return;
        }
        BoxedRegion boxed{{}, size};
        for (const std::uint32_t n : region_leaves_) boxed.boxes.push_back(box(n));
        std::sort(boxed.boxes.begin(), boxed.boxes.end(),
                  [](const Box& a, const Box& b) { return std::tie(a.lo, a.hi) < std::tie(b.lo, b.hi); });
        ex_.boxes = std::move(boxed);
    }

    const Space& space_;
    Policy& policy_;
    const SearchOptions& opt_;
    const bool trial_;
    const Positions seed_;
    const std::chrono::steady_clock::time_point started_;
    Explanation ex_;
    std::vector<Node> nodes_;
    std::vector<std::uint64_t> ranges_;  // per node: the lo positions, then the hi positions
    std::vector<bool> in_region_;        // by node
    std::vector<std::uint32_t> region_leaves_;
    std::vector<Piece> pieces_;
    std::optional<Distance> nearest_;
    std::vector<std::uint32_t> todo_;
    std::uint64_t proved_states_ = 0;  // in boxes the policy proved
    bool unprofitable_ = false;         // the trial failed
};

}  // namespace

std::optional<std::string> bounds_options_refusal(const SearchOptions& opt) {
    if (opt.mode != Mode::exact) return std::string("mode ") + to_string(opt.mode) + " (it answers exact mode only)";
    if (opt.validity) return std::string("constraints (a box's bounds cannot tell which of its states exist)");
    if (opt.max_distance) return std::string("a maximum distance");
    if (opt.max_depth) return std::string("a maximum depth");
    if (opt.keep_continuation) return std::string("a checkpoint");
    return std::nullopt;
}

StateSet region_states(const Space& space, const Explanation& ex) {
    if (!ex.boxes) return ex.region;
    if (space.size > (StateIndex{1} << 40))
        throw std::invalid_argument("a region of " + std::to_string(ex.boxes->size) + " states in a space of " +
                                    std::to_string(space.size) + " is too large to write state by state");
    StateSet states = StateSet::from_parts(space.size, true, std::vector<std::uint64_t>(space.size / 64 + 1, 0));
    for (const Box& b : ex.boxes->boxes) for_each_state(space, b, [&](StateIndex s) { states.insert(s); });
    return states;
}

std::optional<Explanation> bounds_region(const Space& space, Policy& policy, StateIndex seed,
                                         const SearchOptions& opt, bool trial) {
    return BoxSearch(space, policy, seed, opt, trial).run();
}

}  // namespace rrcf
