// The search visits states in order of metric distance from the seed, with a
// bucket (Dial) queue; with all weights 1 this is exactly breadth-first search.
//
// Why metric order certifies minimal counterfactuals: in a product space with
// these metrics every geodesic from s0 is a chain of unit perturbations whose
// distances strictly increase, so every state closer than the nearest
// counterfactual is reachable from s0 through states of the seed action. Once
// every bucket below distance B is exhausted (and nothing below B was cut off by
// a bound), every state at distance < B up to rho has been opened.
//
// A bucket is opened as one layer, in parallel chunks when jobs > 1. Results
// are sets, so the order inside a layer cannot change them; where a budget ends
// the search inside a layer, the layer is first sorted by state index, so the
// states opened are the same for any order and any number of threads.
#include "rrcf/search.hpp"

#include "core/box_search.hpp"
#include "core/certify.hpp"
#include "core/frontier.hpp"
#include "core/metric_walk.hpp"
#include "core/region_fill.hpp"
#include "core/threads.hpp"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <limits>
#include <stdexcept>
#include <unordered_set>

namespace rrcf {

namespace {

constexpr Distance kInfinity = std::numeric_limits<Distance>::max();
constexpr std::size_t kSortLayers = 1 << 16;

// Queue entries are one word: the state, its hop count in bits 40..62 when
// max_depth is tracked, and bit 63 set when it was queued below its distance.
constexpr std::uint64_t kBelowBucket = std::uint64_t{1} << 63;
constexpr unsigned kHopShift = 40;
constexpr std::uint64_t kMaxHops = (std::uint64_t{1} << 23) - 1;

struct EntryCodec {
    bool hops;
    StateIndex state(std::uint64_t e) const {
        return hops ? e & ((std::uint64_t{1} << kHopShift) - 1) : e & ~kBelowBucket;
    }
    std::uint64_t hop_count(std::uint64_t e) const { return hops ? (e & ~kBelowBucket) >> kHopShift : 0; }
    std::uint64_t make(StateIndex s, std::uint64_t hop_count) const {
        return hops ? s | (std::min(hop_count, kMaxHops) << kHopShift) : s;
    }
};

// What opening part of a layer produced, merged into the search afterwards.
struct LayerOutput {
    BucketQueue* queue = nullptr;  // single-threaded: enqueue directly, at or above `current`
    Distance current = 0;
    std::vector<std::vector<std::uint64_t>> next;  // else entries to enqueue, by queue slot
    std::vector<StateIndex> region;
    std::vector<Counterfactual> counterfactuals;
    std::uint64_t visited = 0;
    Distance cut_below = kInfinity;  // smallest distance a bound cut off
    Distance nearest_invalid = kInfinity;
    bool cut_by_depth = false, cut_by_distance = false, skipped = false;
    std::vector<StateIndex> states;  // scratch
    std::vector<ActionId> actions;
};

class Search {
public:
    Search(const Space& space, Policy& policy, StateIndex seed, const SearchOptions& opt)
        : space_(space), policy_(policy), seed_(seed), opt_(opt),
          seed_pos_(positions_of(space, seed)), codec_{opt.max_depth.has_value()}, visited_(space.size, opt.max_memory),
          queue_(std::max<Distance>(max_step(space), 1)),
          parallel_(opt.jobs > 1 && policy.answers_concurrently() && visited_.dense() && !opt.max_depth),
          batch_(std::max<std::size_t>(opt.batch_size, 1)) {}

    // A fresh search from the seed, or one going on from `from`.
    Explanation run(const Continuation* from);

private:
    // How the visited set is touched: a hash set, a bitset, a bitset shared by threads.
    enum Access { hashed, dense, shared };
    template <Access A>
    void open(std::span<const std::uint64_t> entries, Distance current, std::optional<Distance> nearest,
              LayerOutput& out);
    template <Access A>
    void expand(StateIndex s, Distance ds, std::uint64_t hops, std::optional<Distance> nearest, LayerOutput& out);
    template <Access A>
    bool seen(StateIndex t) {
        if constexpr (A == shared)
            return visited_.contains_atomic(t);
        else if constexpr (A == dense)
            return visited_.contains_dense(t);
        else
            return visited_.contains(t);
    }
    template <Access A>
    bool mark(StateIndex t) {
        if constexpr (A == shared)
            return visited_.insert_atomic(t);
        else if constexpr (A == dense)
            return visited_.insert_dense(t);
        else
            return visited_.insert(t);
    }
    // The steps of run(): the seed, each layer (in chunks or in parallel), a stop, the claims.
    void open_seed();
    bool open_next_layer();
    std::size_t allowance(std::size_t size, std::optional<StopReason>& stop) const;
    void open_in_parallel(std::span<const std::uint64_t> todo, std::optional<Distance> nearest);
    std::size_t open_in_chunks(std::span<const std::uint64_t> todo, std::size_t layer_size,
                               std::optional<Distance> nearest, std::optional<StopReason>& stop);
    void stop(StopReason why, std::span<const std::uint64_t> unfinished, std::optional<Distance> nearest);
    void certify();
    void merge(LayerOutput& out, Distance current);
    void restore(const Continuation& from, Distance& current);
    Continuation capture(Distance current, std::span<const std::uint64_t> unfinished, std::optional<Distance> nearest);
    void sort_by_state(std::vector<std::uint64_t>& layer);
    // The limit the search has reached ("time", "memory"), if any; checked between chunks.
    std::optional<StopReason> limit_reached(std::size_t layer_entries) const;

    const Space& space_;
    Policy& policy_;
    StateIndex seed_;
    const SearchOptions& opt_;
    Positions seed_pos_;
    EntryCodec codec_;
    VisitedSet visited_;
    BucketQueue queue_;
    Explanation ex_;
    SearchClaims claims_;  // what it has established towards its claims (a budget stop is not counted in truncated)
    std::vector<std::uint64_t> unfinished_;  // on resuming: the rest of the layer at `current`
    std::optional<Distance> unfinished_nearest_;
    double earlier_s_ = 0;                   // on resuming: the time the search had already run
    std::vector<std::uint64_t> layer_bits_;  // scratch for sort_by_state, kept all zero
    std::chrono::steady_clock::time_point started_ = std::chrono::steady_clock::now();
    Distance current_ = 0;                // the distance being opened
    Distance settled_below_ = kInfinity;  // a stop or the cutoff: every state closer than this was opened
    bool budget_stopped_ = false;
    // Layers in parallel only where calls do not wait for each other (a table, a
    // network): threads waiting on a program, which answers one call at a time,
    // only slow the search (docs/performance.md).
    const bool parallel_;
    const std::size_t batch_;
    LayerOutput out_;  // single-threaded layers
    std::optional<tbb::task_arena> arena_;
    std::optional<tbb::enumerable_thread_specific<LayerOutput>> outputs_;
};

std::optional<StopReason> Search::limit_reached(std::size_t layer_entries) const {
    if (opt_.progress) opt_.progress({ex_.stats.opened, ex_.stats.visited, current_});
    if (auto hit = interrupt_or_time(opt_, started_)) return hit;
    if (opt_.max_memory) {
        const std::uint64_t used = visited_.memory_bytes() + queue_.memory_bytes() + 8 * layer_entries +
                                   ex_.region.memory_bytes() + 8 * layer_bits_.capacity() +
                                   sizeof(Counterfactual) * (ex_.boundary.capacity() + ex_.minimal.capacity());
        if (used > *opt_.max_memory) return StopReason::memory;
    }
    return std::nullopt;
}

// Large dense layers are sorted through a bitset (linear time); small ones,
// those of hashed spaces and those carrying hop counts, by comparison.
void Search::sort_by_state(std::vector<std::uint64_t>& layer) {
    auto by_state = [&](std::uint64_t a, std::uint64_t b) { return codec_.state(a) < codec_.state(b); };
    const bool bits_fit = !layer_bits_.empty() || !opt_.max_memory ||
                          visited_.memory_bytes() + VisitedSet::bitset_bytes(space_.size) <= *opt_.max_memory;
    if (layer.size() < kSortLayers || codec_.hops || !visited_.dense() || !bits_fit) {
        std::sort(layer.begin(), layer.end(), by_state);
        return;
    }
    if (layer_bits_.empty()) layer_bits_.assign(space_.size / 64 + 1, 0);
    std::vector<std::uint64_t> below;  // entries queued below their distance keep their flag
    StateIndex lo = ~StateIndex{0}, hi = 0;
    for (std::uint64_t e : layer) {
        if (e & kBelowBucket) {
            below.push_back(e);
            continue;
        }
        layer_bits_[e >> 6] |= std::uint64_t{1} << (e & 63);
        lo = std::min(lo, e);
        hi = std::max(hi, e);
    }
    std::sort(below.begin(), below.end(), by_state);
    std::size_t n = 0, b = 0;
    if (hi >= lo)
        for (std::size_t w = lo >> 6; w <= (hi >> 6); ++w) {
            for (std::uint64_t word = layer_bits_[w]; word; word &= word - 1) {
                const StateIndex s = w * 64 + static_cast<unsigned>(__builtin_ctzll(word));
                while (b < below.size() && codec_.state(below[b]) < s) layer[n++] = below[b++];
                layer[n++] = s;
            }
            layer_bits_[w] = 0;
        }
    while (b < below.size()) layer[n++] = below[b++];
}

template <Search::Access A>
void Search::expand(StateIndex s, Distance ds, std::uint64_t hops, std::optional<Distance> nearest, LayerOutput& out) {
    for_each_neighbour(
        space_, s, [&](StateIndex t, std::size_t j, std::uint64_t p, std::uint64_t q) __attribute__((always_inline)) {
            if (seen<A>(t)) return;
            // d(s0,t) differs from d(s0,s) in factor j only.
            const Distance dt =
                ds - factor_distance(space_, j, seed_pos_[j], p) + factor_distance(space_, j, seed_pos_[j], q);
            const bool beyond_distance = opt_.max_distance && dt > *opt_.max_distance;
            const bool beyond_depth = opt_.max_depth && hops + 1 > *opt_.max_depth;
            if (beyond_distance || beyond_depth) {
                out.cut_below = std::min(out.cut_below, dt);
                (beyond_depth ? out.cut_by_depth : out.cut_by_distance) = true;
                return;
            }
            if (opt_.mode == Mode::cutoff && nearest && dt > *nearest) {
                out.skipped = true;  // Algorithm 2 never enqueues beyond the nearest distance
                return;
            }
            if (opt_.validity && !opt_.validity->valid(t)) {
                if (mark<A>(t)) out.nearest_invalid = std::min(out.nearest_invalid, dt);  // marked: judged once
                return;
            }
            if (!mark<A>(t)) return;
            ++out.visited;
            const std::uint64_t e = codec_.make(t, hops + 1);
            if (out.queue) {
                if (dt >= out.current)
                    out.queue->push(dt, e);
                else
                    out.queue->push(out.current, e | kBelowBucket);
            } else {
                if (out.next.empty()) out.next.resize(queue_.slots());
                if (dt >= out.current)
                    out.next[dt % out.next.size()].push_back(e);
                else
                    out.next[out.current % out.next.size()].push_back(e | kBelowBucket);
            }
        });
}

template <Search::Access A>
void Search::open(std::span<const std::uint64_t> entries, Distance current, std::optional<Distance> nearest,
                  LayerOutput& out) {
    out.states.resize(entries.size());
    out.actions.assign(entries.size(), 0);
    for (std::size_t k = 0; k < entries.size(); ++k) out.states[k] = codec_.state(entries[k]);
    policy_.act(out.states, out.actions);
    for (std::size_t k = 0; k < entries.size(); ++k) {
        const StateIndex s = out.states[k];
        const Distance d = entries[k] & kBelowBucket ? distance(space_, seed_, s) : current;
        if (out.actions[k] == ex_.seed_action) {
            out.region.push_back(s);
            expand<A>(s, d, codec_.hop_count(entries[k]), nearest, out);
        } else {
            out.counterfactuals.push_back({s, out.actions[k], d});
        }
    }
}

void Search::merge(LayerOutput& out, Distance) {
    for (std::size_t slot = 0; slot < out.next.size(); ++slot) queue_.append(slot, out.next[slot]);
    ex_.region.insert_all(out.region);
    for (const Counterfactual& c : out.counterfactuals) {
        ++ex_.boundary_size;
        if (ex_.boundary_listed) {
            if (opt_.boundary_limit && ex_.boundary.size() >= *opt_.boundary_limit) {
                ex_.boundary_listed = false;
                std::vector<Counterfactual>().swap(ex_.boundary);
            } else {
                ex_.boundary.push_back(c);
            }
        }
        if (!claims_.nearest || c.distance < *claims_.nearest) {
            claims_.nearest = c.distance;
            ex_.minimal.clear();
        }
        if (c.distance == *claims_.nearest) ex_.minimal.push_back(c);
    }
    ex_.stats.visited += out.visited;
    claims_.cut_below = std::min(claims_.cut_below, out.cut_below);
    if (out.nearest_invalid != kInfinity)
        claims_.nearest_invalid = std::min(claims_.nearest_invalid.value_or(kInfinity), out.nearest_invalid);
    claims_.truncated = claims_.truncated || out.cut_by_depth || out.cut_by_distance || out.skipped;
    // In radius mode the ball is the question asked, not a budget.
    if (!claims_.cut_stop && (out.cut_by_depth || (out.cut_by_distance && opt_.mode != Mode::radius)))
        claims_.cut_stop = out.cut_by_depth ? StopReason::max_depth : StopReason::max_distance;
    out.region.clear();
    out.counterfactuals.clear();
    out.visited = 0;
    out.cut_below = out.nearest_invalid = kInfinity;
    out.cut_by_depth = out.cut_by_distance = out.skipped = false;
}

void Search::restore(const Continuation& from, Distance& current) {
    const auto check_state = [&](StateIndex st) {
        if (st >= space_.size) throw std::invalid_argument("a state outside the space");
    };
    if (from.mode != opt_.mode || from.seed != seed_ || from.max_distance != opt_.max_distance ||
        from.max_depth != opt_.max_depth)
        throw std::invalid_argument("it was made with another mode, seed, max_distance or max_depth");
    visited_.restore(from.visited_dense, from.visited, space_.size);
    current = from.current;
    for (const Continuation::Bucket& b : from.queue) {
        if (b.distance < current || b.distance - current >= queue_.slots())
            throw std::invalid_argument("a queued distance outside the search's window");
        for (std::uint64_t e : b.entries) check_state(codec_.state(e));
        for (std::uint64_t e : b.entries) queue_.push(b.distance, e);
    }
    for (std::uint64_t e : from.unfinished) check_state(codec_.state(e));
    unfinished_ = from.unfinished;
    unfinished_nearest_ = from.unfinished_nearest;
    if (from.region.universe() != space_.size) throw std::invalid_argument("its region does not fit this space");
    ex_.region = from.region;
    for (const auto* list : {&from.boundary, &from.minimal})
        for (const Counterfactual& c : *list) check_state(c.state);
    ex_.seed_action = from.seed_action;
    ex_.boundary = from.boundary;
    ex_.minimal = from.minimal;
    ex_.boundary_listed = from.boundary_listed;
    ex_.boundary_size = from.boundary_size;
    claims_ = from.claims;
    ex_.stats = from.stats;
    earlier_s_ = from.stats.elapsed_s;
}

Continuation Search::capture(Distance current, std::span<const std::uint64_t> unfinished,
                             std::optional<Distance> nearest) {
    Continuation c;
    c.mode = opt_.mode;
    c.seed = seed_;
    c.seed_action = ex_.seed_action;
    c.max_distance = opt_.max_distance;
    c.max_depth = opt_.max_depth;
    c.current = current;
    c.queue = queue_.buckets(current);
    c.unfinished.assign(unfinished.begin(), unfinished.end());
    if (!unfinished.empty()) c.unfinished_nearest = nearest;
    c.region = ex_.region;
    c.boundary = ex_.boundary;
    c.minimal = ex_.minimal;
    c.boundary_listed = ex_.boundary_listed;
    c.boundary_size = ex_.boundary_size;
    c.claims = claims_;
    c.stats = ex_.stats;
    c.stats.elapsed_s = earlier_s_ + std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
    c.visited_dense = visited_.dense();
    c.visited = visited_.release();  // last: the search is over
    return c;
}

Explanation Search::run(const Continuation* from) {
    ex_.mode = opt_.mode;
    ex_.cf_search = opt_.cf_search;
    ex_.seed = seed_;
    ex_.region = StateSet(space_.size);
    if (from)
        restore(*from, current_);
    else
        open_seed();
    if (parallel_) {  // threads only when asked: even an idle arena costs a single-threaded search its start-up
        arena_.emplace(arena_threads(opt_.jobs));
        outputs_.emplace();
    }
    while (open_next_layer()) {}
    certify();
    ex_.stats.elapsed_s =
        earlier_s_ + std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
    return std::move(ex_);
}

// The seed alone: its action is what the region keeps.
void Search::open_seed() {
    std::vector<StateIndex> one{seed_};
    std::vector<ActionId> action(1);
    policy_.act(one, action);
    ex_.seed_action = action[0];
    visited_.insert(seed_);
    ex_.stats.visited = ex_.stats.opened = ex_.stats.policy_queries = 1;
    LayerOutput first;
    first.region.push_back(seed_);
    expand<hashed>(seed_, 0, 0, std::nullopt, first);
    merge(first, 0);
}

// A budget, time, memory or interrupt stop: nothing at `current_` or beyond is settled.
void Search::stop(StopReason why, std::span<const std::uint64_t> unfinished, std::optional<Distance> nearest) {
    ex_.stopped = why;
    budget_stopped_ = true;
    settled_below_ = current_;
    if (opt_.keep_continuation) ex_.continuation = capture(current_, unfinished, nearest);
}

// How much of a layer of `size` entries the count budgets allow; sets `stop` when they end it.
std::size_t Search::allowance(std::size_t size, std::optional<StopReason>& stop) const {
    std::size_t allowed = size;
    auto limit = [&](const std::optional<std::uint64_t>& budget, std::uint64_t used, StopReason name) {
        if (budget && *budget - used < allowed) {
            allowed = static_cast<std::size_t>(*budget - used);
            stop = name;
        }
    };
    limit(opt_.max_expanded, ex_.stats.opened, StopReason::max_expanded);
    limit(opt_.max_policy_queries, ex_.stats.policy_queries, StopReason::max_policy_queries);
    return allowed;
}

// Opens the next bucket as one layer; false when the search is over.
bool Search::open_next_layer() {
    // On resuming, the rest of a layer comes first, opened as its start was.
    const bool resumed_layer = !unfinished_.empty();
    if (!resumed_layer) {
        if (!queue_.advance(current_)) return false;
        if (opt_.mode == Mode::cutoff && claims_.nearest && current_ > *claims_.nearest) {
            claims_.truncated = true;  // the remaining entries all lie beyond rho
            settled_below_ = current_;
            return false;
        }
    }
    std::optional<StopReason> budget_stop = limit_reached(0);
    if (budget_stop) {  // nothing of this layer opened yet
        stop(*budget_stop, unfinished_, unfinished_nearest_);
        return false;
    }
    std::vector<std::uint64_t> layer;
    std::optional<Distance> nearest = claims_.nearest;  // fixed for the layer: the same for any order
    if (resumed_layer) {
        layer.swap(unfinished_);
        nearest = unfinished_nearest_;
    } else {
        layer = queue_.take(current_);
    }
    std::size_t allowed = allowance(layer.size(), budget_stop);
    // Sorted by state: where a budget ends the layer, a canonical part of it,
    // whatever the order it was queued in; for large layers, memory locality
    // (the policy table and the visited bits are then read in index order).
    if (budget_stop || layer.size() >= kSortLayers) sort_by_state(layer);
    const std::span<const std::uint64_t> todo(layer.data(), allowed);
    if (parallel_ && todo.size() >= 2 * batch_)
        open_in_parallel(todo, nearest);
    else
        allowed = open_in_chunks(todo, layer.size(), nearest, budget_stop);
    ex_.stats.opened += allowed;
    ex_.stats.policy_queries += allowed;
    if (budget_stop) {
        stop(*budget_stop, std::span<const std::uint64_t>(layer).subspan(allowed), nearest);
        return false;
    }
    queue_.recycle(std::move(layer));
    return true;
}

void Search::open_in_parallel(std::span<const std::uint64_t> todo, std::optional<Distance> nearest) {
    arena_->execute([&] {
        // Whole batches (a network pads a partial one to a power of two).
        const std::size_t batches = (todo.size() + batch_ - 1) / batch_;
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, batches, 1), [&](const auto& r) {
            LayerOutput& local = outputs_->local();
            local.current = current_;
            const std::size_t first = r.begin() * batch_;
            open<shared>(todo.subspan(first, std::min(r.size() * batch_, todo.size() - first)), current_, nearest,
                         local);
        });
    });
    for (LayerOutput& o : *outputs_) {
        merge(o, current_);
        for (auto& slot : o.next) std::vector<std::uint64_t>().swap(slot);  // layers vary; keep no peak
    }
}

// Opens `todo` a batch at a time, checking time and memory between batches;
// returns how many entries were opened.
std::size_t Search::open_in_chunks(std::span<const std::uint64_t> todo, std::size_t layer_size,
                                   std::optional<Distance> nearest, std::optional<StopReason>& stop) {
    out_.queue = &queue_;
    out_.current = current_;
    std::size_t done = 0;
    for (; done < todo.size(); done += batch_) {
        if (done > 0)
            if (auto hit = limit_reached(layer_size)) {
                stop = hit;
                break;
            }
        const auto chunk = todo.subspan(done, std::min(batch_, todo.size() - done));
        if (visited_.dense())
            open<dense>(chunk, current_, nearest, out_);
        else
            open<hashed>(chunk, current_, nearest, out_);
        merge(out_, current_);
    }
    out_.queue = nullptr;
    return std::min(done, todo.size());
}

// What the search may claim, from what it opened and what cut it short.
void Search::certify() {
    if (!ex_.stopped) ex_.stopped = claims_.cut_stop;
    rrcf::certify(ex_, {claims_.nearest, std::min(settled_below_, claims_.cut_below),
                        claims_.truncated || budget_stopped_, claims_.nearest_invalid});
}

// The engine that answers: the one asked for, or auto's choice; throws when
// the one asked for cannot answer.
Engine engine_for(const Space& space, const Policy& policy, const SearchOptions& opt) {
    if (opt.engine == Engine::fill && !fill_applies(space, opt))
        throw std::invalid_argument("the fill engine cannot answer with " + *fill_refusal(space, opt));
    if (opt.engine == Engine::bounds)
        if (const auto why = bounds_refusal(policy, opt)) throw std::invalid_argument("the bounds engine cannot answer: " + *why);
    if (opt.engine != Engine::automatic) return opt.engine;
    if (policy.answers_from_memory() && fill_applies(space, opt)) return Engine::fill;
    if (space.size > kBoundsAutoStates && !bounds_refusal(policy, opt)) return Engine::bounds;
    return Engine::queue;
}

void validate(const Space& space, const SearchOptions& opt) {
    if (const auto refusal = options_refusal(space, opt)) throw std::invalid_argument(refusal->why);
}

}  // namespace

std::optional<OptionsRefusal> options_refusal(const Space& space, const SearchOptions& opt) {
    if (opt.mode == Mode::radius && !opt.max_distance) return OptionsRefusal{"mode", "radius mode needs a maximum distance"};
    for (const auto& [name, budget] : {std::pair{"max_expanded", opt.max_expanded},
                                       std::pair{"max_policy_queries", opt.max_policy_queries}})
        if (budget && *budget == 0) return OptionsRefusal{name, "a budget must allow at least the seed state"};
    if (opt.max_depth && space.size > (StateIndex{1} << kHopShift))
        return OptionsRefusal{"max_depth", "max_depth is supported on spaces of at most 2^40 states; this one has " +
                                               std::to_string(space.size)};
    return std::nullopt;
}

Explanation explain(const Space& space, Policy& policy, StateIndex seed, const SearchOptions& opt) {
    if (seed >= space.size) throw std::invalid_argument("the seed state is outside the space");
    if (opt.validity && !opt.validity->valid(seed)) throw std::invalid_argument("the seed state is invalid");
    validate(space, opt);
    const Engine engine = engine_for(space, policy, opt);
    std::optional<Explanation> boxed;
    if (engine == Engine::bounds) boxed = bounds_region(space, policy, seed, opt, opt.engine == Engine::automatic);
    Explanation ex = engine == Engine::fill ? fill_region(space, policy, seed, opt)
                     : boxed                ? std::move(*boxed)
                                            : Search(space, policy, seed, opt).run(nullptr);
    walk_by_metric(space, policy, opt, ex);
    return ex;
}

std::optional<std::string> bounds_refusal(const Policy& policy, const SearchOptions& opt) {
    if (auto why = bounds_options_refusal(opt)) return why;
    return policy.box_refusal();
}

Explanation resume(const Space& space, Policy& policy, const Continuation& from, const SearchOptions& opt) {
    if (from.seed >= space.size) throw std::invalid_argument("its seed state is outside the space");
    validate(space, opt);
    Explanation ex = Search(space, policy, from.seed, opt).run(&from);
    walk_by_metric(space, policy, opt, ex);
    return ex;
}

}  // namespace rrcf
