// The atlas in four steps: ask the policy every valid state; a distance
// transform, factor by factor, carrying per state the two nearest states of
// distinct actions; read rho and the nearest state off it (handing its memory
// back as it goes); label the regions with a union-find over the neighbour
// edges of equal action.
//
// Why the transform is exact: every metric is a sum of per-factor terms, so the
// nearest state differing in factors 0..j is the nearest, along factor j, of the
// nearest differing in factors 0..j-1 (one pass per factor, as Felzenszwalb and
// Huttenlocher's L1 transforms). Keeping the two nearest of distinct actions, by
// (distance, index), is enough: the nearest with an action other than a is one
// of them, for every a, and the two of a union are among the two of its parts.
#include "rrcf/atlas.hpp"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstring>
#include <map>
#include <stdexcept>
#include <type_traits>

#include "core/slab_plan.hpp"
#include "core/threads.hpp"

namespace rrcf {

namespace {

constexpr std::uint32_t kNone = Atlas::kNone;
constexpr StateIndex kBlockLines = 256;  // lines swept together

// A candidate of the transform: a state, its action, and its distance from the
// cell that holds it. Two layouts with one interface, ordered by (distance, index).
//
// Compact: the three in one word, compared as a number (the action follows from
// the index, so it never decides). 8 bytes; for distances below 2^24 - 1 and
// actions 0..254 (255 is the empty candidate's).
struct CompactCandidate {
    static constexpr std::uint64_t kMaxDistance = (std::uint64_t{1} << 24) - 2;
    static constexpr std::int64_t kMaxAction = 254;
    std::uint64_t v = ~std::uint64_t{0};

    static CompactCandidate at(StateIndex state, std::int16_t action) {
        return {(state << 8) | static_cast<std::uint64_t>(action)};
    }
    bool empty() const { return v == ~std::uint64_t{0}; }
    std::uint32_t d() const { return static_cast<std::uint32_t>(v >> 40); }
    std::uint32_t state() const { return static_cast<std::uint32_t>(v >> 8); }
    std::int16_t action() const { return static_cast<std::int16_t>(v & 0xff); }
    CompactCandidate plus(std::uint32_t w) const { return {v + (std::uint64_t{w} << 40)}; }
    bool operator<(const CompactCandidate& o) const { return v < o.v; }
};

// Wide: every field whole, packed to 10 bytes (x86 loads unaligned words at no cost).
struct __attribute__((packed)) WideCandidate {
    static constexpr std::uint64_t kMaxDistance = kNone - 2;
    static constexpr std::int64_t kMaxAction = 32767;
    std::uint32_t d_ = kNone, state_ = kNone;
    std::int16_t action_ = -2;  // never an action (-1 marks invalid states)

    static WideCandidate at(StateIndex state, std::int16_t action) {
        return {0, static_cast<std::uint32_t>(state), action};
    }
    bool empty() const { return d_ == kNone; }
    std::uint32_t d() const { return d_; }
    std::uint32_t state() const { return state_; }
    std::int16_t action() const { return action_; }
    WideCandidate plus(std::uint32_t w) const { return {d_ + w, state_, action_}; }
    bool operator<(const WideCandidate& o) const { return d_ != o.d_ ? d_ < o.d_ : state_ < o.state_; }
};
static_assert(sizeof(CompactCandidate) == 8 && sizeof(WideCandidate) == 10);

// The two nearest states of distinct actions, nearest first. An empty
// candidate's action matches no real one, and it orders after every real one.
template <class C>
struct Nearest {
    C first, second;

    void merge(const C& c) {
        if (c.action() == first.action()) {
            if (c < first) first = c;
        } else if (c.action() == second.action()) {
            if (c < second) second = c;
            if (second < first) std::swap(first, second);
        } else if (c < first) {
            second = first;
            first = c;
        } else if (c < second) {
            second = c;
        }
    }
    void merge_shifted(const Nearest& n, std::uint32_t w) {
        if (!n.first.empty()) merge(n.first.plus(w));
        if (!n.second.empty()) merge(n.second.plus(w));
    }
};

// The cells of factor j's lines: line `l` (0 <= l < size / n) holds states
// base(l) + p * stride for p in 0..n-1. A group is the stride lines of one
// value of the factors before j, over states [g * n * stride, (g + 1) * n * stride).
// Lines are visited in blocks of up to kBlockLines consecutive lines of one
// group, whose cells at position p are contiguous from base(first) + p * stride:
// stepping p outside and the lines inside reads memory in runs, not a cell a
// stride apart.
struct Lines {
    StateIndex stride, n, count;
    StateIndex base(StateIndex l) const { return (l / stride) * n * stride + l % stride; }
    StateIndex groups() const { return count / stride; }
    StateIndex width() const { return std::min(stride, kBlockLines); }
    StateIndex per_group() const { return (stride + width() - 1) / width(); }
    StateIndex blocks() const { return groups() * per_group(); }
    struct Block {
        StateIndex first, lines;
    };
    Block block(StateIndex b) const {
        const StateIndex group = b / per_group(), first = group * stride + (b % per_group()) * width();
        return {first, std::min(first + width(), (group + 1) * stride) - first};
    }
};

Lines lines_of(const Space& space, std::size_t j) {
    const StateIndex n = space.factors[j].size;
    return {space.strides[j], n, space.size / n};
}

// The factors' passes in the order the transform runs them under `plan`: for
// one slab every factor in index order; for several the inner factors' (from
// plan.inner on) slab by slab, then the outer ones'. The distance bound
// (widest_distance) and the work (transform_whole, transform_slabs) both take
// it from here: a bound of another order than the work's gave a wrong rho once.
struct PassOrder {
    std::vector<std::size_t> inner, outer;
    std::vector<std::size_t> all() const {
        std::vector<std::size_t> out = inner;
        out.insert(out.end(), outer.begin(), outer.end());
        return out;
    }
};

PassOrder pass_order(const Space& space, const SlabPlan& plan) {
    PassOrder order;
    const std::size_t split = plan.slabs == 1 ? 0 : plan.inner;
    for (std::size_t j = 0; j < space.factors.size(); ++j)
        if (perturbable(space.factors[j])) (j >= split ? order.inner : order.outer).push_back(j);
    return order;
}

// The largest distance the transform computes in that order; nullopt where it
// passes what the wide candidates hold. Not only the largest in a slice: within
// a pass a candidate is offered one step on from where it lies, and along a
// cyclic factor it may lie the long way round (n - 1 steps) until the short way
// arrives, so a pass adds up to n steps (one for a categorical factor) to the
// largest distance of the passes before it. The order changes the bound, not
// the answer.
std::optional<std::uint64_t> widest_distance(const Space& space, const std::vector<std::size_t>& order) {
    std::uint64_t before = 0, widest = 0;
    for (std::size_t j : order) {
        const Factor& f = space.factors[j];
        const FactorKind kind = space.metric_kinds[j];
        const std::uint64_t far = kind == FactorKind::numeric       ? f.size - 1
                                  : kind == FactorKind::categorical ? 1
                                                                    : f.size / 2;
        const std::uint64_t offered = kind == FactorKind::categorical ? 1 : f.size;
        std::uint64_t in_pass = 0, after = 0;
        if (__builtin_mul_overflow(offered, f.weight, &in_pass) || __builtin_add_overflow(before, in_pass, &in_pass) ||
            __builtin_mul_overflow(far, f.weight, &after) || __builtin_add_overflow(before, after, &after))
            return std::nullopt;
        widest = std::max(widest, in_pass);
        before = after;
        if (widest > WideCandidate::kMaxDistance) return std::nullopt;
    }
    return widest;
}

void check_fits(const Space& space) {
    if (space.size > kMaxAtlasStates)
        throw std::invalid_argument("the space has " + std::to_string(space.size) + " states; an atlas holds at most " +
                                    std::to_string(kMaxAtlasStates));
    if (!widest_distance(space, pass_order(space, {}).all()))
        throw std::invalid_argument(
            "distances in this space pass 2^32 - 2 (the largest in a slice, plus one round of a factor's values "
            "that the transform may take): too far for an atlas");
}

// The transform's candidates and slabs: the first of compact in slabs, wide in
// slabs, compact in one, wide in one whose distances (in its order) and
// actions (`actions` of them) its candidates hold. Wide in one holds whatever
// check_fits let through.
struct TransformChoice {
    bool compact = false;
    SlabPlan plan;
};

TransformChoice choose_transform(const Space& space, std::int64_t actions, std::uint64_t budget) {
    for (const std::uint64_t b : {budget, std::uint64_t{0}}) {
        for (const bool compact : {true, false}) {
            if (compact && actions - 1 > CompactCandidate::kMaxAction) continue;
            const std::uint64_t cell = 2 * (compact ? sizeof(CompactCandidate) : sizeof(WideCandidate));
            const SlabPlan plan = plan_slabs(space, cell, b);
            const auto widest = widest_distance(space, pass_order(space, plan).all());
            if (widest && *widest <= (compact ? CompactCandidate::kMaxDistance : WideCandidate::kMaxDistance))
                return {compact, plan};
        }
    }
    return {false, plan_slabs(space, 2 * sizeof(WideCandidate), 0)};
}

// An action as the atlas holds it: 1 byte where at most 255 are answered
// (255: invalid), else 2 (-1: invalid).
template <class A>
constexpr A kInvalid = std::is_same_v<A, std::uint8_t> ? A(255) : A(-1);

template <class A>
class AtlasBuilder {
public:
    AtlasBuilder(const Space& space, Policy& policy, const AtlasOptions& o)
        : space_(space), policy_(policy), o_(o), arena_(arena_threads(o.jobs)) {}

    Atlas build() {
        check_fits(space_);
        auto started = std::chrono::steady_clock::now();
        const auto lap = [&started] {
            const auto now = std::chrono::steady_clock::now();
            const double s = std::chrono::duration<double>(now - started).count();
            started = now;
            return s;
        };
        std::int16_t most = -1;
        if (!ask_policy(most)) return interrupted();
        atlas_.ask_s = lap();
        const TransformChoice choice = choose_transform(space_, most + 1, o_.slab_bytes);
        const bool done =
            choice.compact ? transform<CompactCandidate>(choice.plan) : transform<WideCandidate>(choice.plan);
        if (!done) return interrupted();
        atlas_.transform_s = lap();
        label_regions();
        if (stop()) return interrupted();
        atlas_.label_s = lap();
        if constexpr (std::is_same_v<A, std::int16_t>)
            if (!o_.stream) atlas_.action = std::move(action_);
        return std::move(atlas_);
    }

private:
    using RhoOut = std::function<void(StateIndex first, const std::uint32_t* rho, const std::uint32_t* nearest,
                                      std::size_t count)>;

    bool stop() const { return o_.interrupt && o_.interrupt->load(std::memory_order_relaxed); }
    Atlas interrupted() {
        atlas_.interrupted = true;
        return std::move(atlas_);
    }
    bool valid(StateIndex s) const { return action_[s] != kInvalid<A>; }
    std::int16_t action(StateIndex s) const { return valid(s) ? static_cast<std::int16_t>(action_[s]) : -1; }

    // body(begin, end) over [0, n) in pieces of `grain`: on the calling thread
    // with one job (no arena to start: a small space is done in microseconds).
    template <class Body>
    void run(StateIndex n, StateIndex grain, Body&& body) {
        if (o_.jobs <= 1) return body(StateIndex{0}, n);
        arena_.execute([&] {
            tbb::parallel_for(tbb::blocked_range<StateIndex>(0, n, std::max<StateIndex>(grain, 1)),
                              [&](const auto& r) { body(r.begin(), r.end()); });
        });
    }

    std::int64_t most_actions() const { return o_.actions > 0 ? static_cast<std::int64_t>(o_.actions) : 32768; }

    bool ask_policy(std::int16_t& most) {
        action_.assign(space_.size, kInvalid<A>);
        std::vector<StateIndex> states;
        std::vector<ActionId> actions;
        std::vector<std::int16_t> streamed;
        const std::size_t batch = std::max<std::size_t>(o_.batch_size, 1);
        const std::int64_t limit =
            std::min<std::int64_t>(most_actions(), std::is_same_v<A, std::uint8_t> ? 255 : 32768);
        for (StateIndex next = 0; next < space_.size;) {
            if (stop()) return false;
            const StateIndex first = next;
            states.clear();
            for (; next < space_.size && states.size() < batch; ++next)
                if (!o_.validity || o_.validity->valid(next)) states.push_back(next);
            actions.resize(states.size());
            policy_.act(states, actions);
            for (std::size_t i = 0; i < states.size(); ++i) {
                if (actions[i] < 0 || actions[i] >= limit)
                    throw std::invalid_argument("the policy answered action " + std::to_string(actions[i]) +
                                                "; an atlas holds actions 0.." + std::to_string(limit - 1));
                action_[states[i]] = static_cast<A>(actions[i]);
                most = std::max(most, static_cast<std::int16_t>(actions[i]));
            }
            atlas_.valid_states += states.size();
            if (o_.stream) {
                streamed.resize(next - first);
                for (StateIndex s = first; s < next; ++s) streamed[s - first] = action(s);
                o_.stream->actions(first, streamed.data(), streamed.size());
            }
            if (o_.progress) o_.progress("asking the policy", next, space_.size, "states");
        }
        return true;
    }

    // --- the distance transform --------------------------------------------

    // Lines first .. first + count - 1 of one block (see Lines) of cells laid
    // out from `cells`, along a factor of weight w and kind `kind`.
    template <class C>
    static void sweep_lines(Nearest<C>* cells, std::uint32_t w, FactorKind kind, const Lines& L, StateIndex first,
                            StateIndex count) {
        Nearest<C>* const start = cells + L.base(first);
        const auto row = [&](StateIndex p) { return start + p * L.stride; };
        const auto step = [&](StateIndex to, StateIndex from) {
            Nearest<C>*t = row(to), *f = row(from);
            for (StateIndex i = 0; i < count; ++i) t[i].merge_shifted(f[i], w);
        };
        switch (kind) {
            case FactorKind::numeric:
                for (StateIndex p = 1; p < L.n; ++p) step(p, p - 1);
                for (StateIndex p = L.n - 1; p-- > 0;) step(p, p + 1);
                break;
            case FactorKind::cyclic:  // twice round each way reaches every cell by its shorter arc
                for (StateIndex k = 1; k < 2 * L.n; ++k) step(k % L.n, (k - 1) % L.n);
                for (StateIndex k = 2 * L.n - 1; k-- > 0;) step(k % L.n, (k + 1) % L.n);
                break;
            case FactorKind::categorical:  // any other value is one change away
                for (StateIndex i = 0; i < count; ++i) {
                    Nearest<C> line;
                    for (StateIndex p = 0; p < L.n; ++p) line.merge_shifted(row(p)[i], 0);
                    for (StateIndex p = 0; p < L.n; ++p) row(p)[i].merge_shifted(line, w);
                }
                break;
        }
    }

    // Factor j's pass over `cells`, laid out as the states of a space whose
    // factor j has stride `stride` and whose cells number `size`; its blocks on
    // the arena with `parallel` (a block's rows stay in cache between its
    // forward and backward sweeps).
    template <class C>
    void pass(Nearest<C>* cells, std::size_t j, StateIndex stride, StateIndex size, bool parallel) {
        const Factor& f = space_.factors[j];
        const Lines L{stride, f.size, size / f.size};
        const auto w = static_cast<std::uint32_t>(f.weight);
        const FactorKind kind = space_.metric_kinds[j];
        const auto blocks = [&](StateIndex begin, StateIndex end) {
            for (StateIndex b = begin; b < end; ++b) {
                const auto [first, lines] = L.block(b);
                sweep_lines(cells, w, kind, L, first, lines);
            }
        };
        if (parallel) return run(L.blocks(), 4096 / L.width(), blocks);
        blocks(0, L.blocks());
    }

    template <class C>
    Nearest<C> seed(StateIndex s) const {  // a state's cell before the passes: itself, where valid
        return valid(s) ? Nearest<C>{C::at(s, action(s)), C{}} : Nearest<C>{};
    }

    // rho and the nearest state of states first .. first + count - 1, whose
    // transformed cells start at `cells`, to `out`, 64 Ki at a time.
    struct RhoBuffers {
        std::vector<std::uint32_t> rho, nearest;
    };
    template <class C>
    void read_off(const Nearest<C>* cells, StateIndex first, StateIndex count, const RhoOut& out,
                  RhoBuffers& buffers) const {
        constexpr StateIndex kChunk = StateIndex{1} << 16;
        std::vector<std::uint32_t>&rho = buffers.rho, &nearest = buffers.nearest;
        rho.resize(std::min(count, kChunk));
        nearest.resize(rho.size());
        for (StateIndex i = 0; i < count; i += kChunk) {
            const StateIndex n = std::min(kChunk, count - i);
            for (StateIndex k = 0; k < n; ++k) {
                const StateIndex s = first + i + k;
                const Nearest<C>& c = cells[i + k];
                const C& other = c.first.action() != action(s) ? c.first : c.second;
                const bool found = valid(s) && !other.empty();
                rho[k] = found ? other.d() : kNone;
                nearest[k] = found ? other.state() : kNone;
            }
            out(first + i, rho.data(), nearest.data(), n);
        }
    }

    template <class C>
    bool transform(const SlabPlan& plan) {
        const RhoOut out = rho_out(plan);
        if (plan.slabs == 1) return transform_whole<C>(pass_order(space_, plan).inner, out);
        return transform_slabs<C>(plan, out);
    }

    // Where rho goes: the stream; else the kept arrays, appended in order from
    // one slab, written in place from several.
    RhoOut rho_out(const SlabPlan& plan) {
        if (o_.stream)
            return [this](StateIndex first, const std::uint32_t* rho, const std::uint32_t* nearest, std::size_t n) {
                o_.stream->rho(first, rho, nearest, n);
            };
        if (plan.slabs == 1) {
            atlas_.rho.reserve(space_.size);
            atlas_.nearest.reserve(space_.size);
            return [this](StateIndex, const std::uint32_t* rho, const std::uint32_t* nearest, std::size_t n) {
                atlas_.rho.insert(atlas_.rho.end(), rho, rho + n);
                atlas_.nearest.insert(atlas_.nearest.end(), nearest, nearest + n);
            };
        }
        atlas_.rho.assign(space_.size, kNone);
        atlas_.nearest.assign(space_.size, kNone);
        return [this](StateIndex first, const std::uint32_t* rho, const std::uint32_t* nearest, std::size_t n) {
            std::copy(rho, rho + n, atlas_.rho.begin() + static_cast<std::ptrdiff_t>(first));
            std::copy(nearest, nearest + n, atlas_.nearest.begin() + static_cast<std::ptrdiff_t>(first));
        };
    }

    // Every pass over every state at once; rho read off from the front, the
    // transform's pages handed back behind it, so that its memory falls as
    // rho's grows.
    template <class C>
    bool transform_whole(const std::vector<std::size_t>& all, const RhoOut& out) {
        StateArray<Nearest<C>> cells;
        cells.reserve(space_.size);  // filled once (a sized vector would write every cell twice)
        for (StateIndex s = 0; s < space_.size; ++s) cells.push_back(seed<C>(s));
        for (std::size_t i = 0; i < all.size(); ++i) {
            if (stop()) return false;
            pass(cells.data(), all[i], space_.strides[all[i]], space_.size, true);
            if (o_.progress) o_.progress("distance transform", i + 1, all.size(), "passes");
        }
        constexpr StateIndex kReleaseEvery = StateIndex{1} << 18;
        RhoBuffers buffers;
        for (StateIndex s = 0; s < space_.size; s += kReleaseEvery) {
            read_off(cells.data() + s, s, std::min(kReleaseEvery, space_.size - s), out, buffers);
            release_front(cells, s + kReleaseEvery);
        }
        return true;
    }

    // The inner factors' passes slab by slab into the scratch, then the outer
    // factors' on blocks of columns read back from it (the order of the passes
    // does not change the transform: each is a min-plus convolution along one
    // factor, and they commute).
    template <class C>
    bool transform_slabs(const SlabPlan& plan, const RhoOut& out) {
        constexpr std::uint64_t cell = sizeof(Nearest<C>);
        std::vector<unsigned char> memory;  // the scratch without a stream (tests)
        if (!o_.stream) memory.resize(space_.size * cell);
        const auto write = [&](std::uint64_t at, const void* data, std::size_t bytes) {
            if (o_.stream) return o_.stream->write_scratch(at, data, bytes);
            std::memcpy(memory.data() + at, data, bytes);
        };
        const auto read = [&](std::uint64_t at, void* data, std::size_t bytes) {
            if (o_.stream) return o_.stream->read_scratch(at, data, bytes);
            std::memcpy(data, memory.data() + at, bytes);
        };
        const auto [inner, outer] = pass_order(space_, plan);
        struct Buffers {
            StateArray<Nearest<C>> cells;  // a slab, then a block of columns
            RhoBuffers rho;
        };
        tbb::enumerable_thread_specific<Buffers> buffers;
        std::atomic<bool> stopped{false};
        std::atomic<std::uint64_t> done{0};
        run(plan.slabs, 1, [&](StateIndex begin, StateIndex end) {
            StateArray<Nearest<C>>& cells = buffers.local().cells;
            cells.reserve(std::max(plan.slab, plan.slabs * plan.width));  // once: a slab, then a block
            cells.resize(plan.slab);
            for (StateIndex t = begin; t < end && !(stopped = stop()); ++t) {
                for (StateIndex i = 0; i < plan.slab; ++i) cells[i] = seed<C>(t * plan.slab + i);
                for (std::size_t j : inner) pass(cells.data(), j, space_.strides[j], plan.slab, false);
                write(t * plan.slab * cell, cells.data(), plan.slab * cell);
                if (o_.progress) o_.progress("distance transform, inner factors", ++done, plan.slabs, "slabs");
            }
        });
        if (stopped || stop()) return false;
        done = 0;
        const StateIndex columns = (plan.slab + plan.width - 1) / plan.width;
        run(columns, 1, [&](StateIndex begin, StateIndex end) {
            auto& [cells, rho] = buffers.local();
            for (StateIndex c = begin; c < end && !(stopped = stop()); ++c) {
                const StateIndex from = c * plan.width, width = std::min(plan.width, plan.slab - from);
                cells.resize(plan.slabs * width);
                for (StateIndex t = 0; t < plan.slabs; ++t)
                    read((t * plan.slab + from) * cell, cells.data() + t * width, width * cell);
                for (std::size_t j : outer)
                    pass(cells.data(), j, space_.strides[j] / plan.slab * width, cells.size(), false);
                for (StateIndex t = 0; t < plan.slabs; ++t)
                    read_off(cells.data() + t * width, t * plan.slab + from, width, out, rho);
                if (o_.progress) o_.progress("distance transform, outer factors", ++done, columns, "column blocks");
            }
        });
        if (o_.stream) o_.stream->drop_scratch();
        return !(stopped || stop());
    }

    // --- the regions -------------------------------------------------------

    // Union-find with the smaller index as root, so that a root is its
    // component's lowest state and the labels follow the index.
    std::uint32_t find(std::uint32_t s) {
        StateArray<std::uint32_t>& parent = atlas_.region;
        while (parent[s] != s) s = parent[s] = parent[parent[s]];
        return s;
    }
    void join(StateIndex a, StateIndex b) {
        if (!valid(a) || !valid(b) || action_[a] != action_[b]) return;
        const std::uint32_t ra = find(static_cast<std::uint32_t>(a)), rb = find(static_cast<std::uint32_t>(b));
        if (ra != rb) atlas_.region[std::max(ra, rb)] = std::min(ra, rb);
    }

    // Factor j's edges in the lines of groups [g0, g1) (see Lines): numeric and
    // cyclic neighbours between positions p0..p1-1, and with `wrap` a cyclic
    // factor's last value and its first; among a categorical factor's values
    // (all of them) a chain through those of one action (a clique and a chain
    // connect the same states).
    struct Edges {
        StateIndex g0, g1, p0, p1;
        bool wrap;
    };
    void join_along(std::size_t j, const Edges& e) {
        const Lines L = lines_of(space_, j);
        const FactorKind kind = space_.metric_kinds[j];
        if (kind != FactorKind::categorical) {
            for (StateIndex b = e.g0 * L.per_group(); b < e.g1 * L.per_group(); ++b) {
                const auto [first, lines] = L.block(b);
                const StateIndex start = L.base(first);
                for (StateIndex p = e.p0; p + 1 < e.p1; ++p)
                    for (StateIndex i = 0; i < lines; ++i)
                        join(start + p * L.stride + i, start + (p + 1) * L.stride + i);
                if (e.wrap && kind == FactorKind::cyclic && L.n > 2)
                    for (StateIndex i = 0; i < lines; ++i) join(start + (L.n - 1) * L.stride + i, start + i);
            }
            return;
        }
        std::vector<StateIndex> last_of_action;
        std::vector<std::int16_t> touched;
        for (StateIndex l = e.g0 * L.stride; l < e.g1 * L.stride; ++l) {
            const StateIndex base = L.base(l);
            for (StateIndex p = 0; p < L.n; ++p) {
                const StateIndex s = base + p * L.stride;
                if (!valid(s)) continue;
                const auto a = static_cast<std::size_t>(action_[s]);
                if (a >= last_of_action.size()) last_of_action.resize(a + 1, kNone);
                if (last_of_action[a] != kNone) join(last_of_action[a], s);
                if (last_of_action[a] == kNone) touched.push_back(static_cast<std::int16_t>(a));
                last_of_action[a] = s;
            }
            for (std::int16_t a : touched) last_of_action[static_cast<std::size_t>(a)] = kNone;
            touched.clear();
        }
    }

    // Threads label pieces of the outermost factor's values (contiguous ranges
    // of states, within which every other factor's edges lie, and whose trees
    // therefore never meet); its edges between pieces are joined after, on the
    // calling thread.
    void join_all() {
        std::size_t k = 0;  // the outermost factor of more than one value
        while (k < space_.factors.size() && space_.factors[k].size < 2) ++k;
        if (k == space_.factors.size()) return;
        const StateIndex n = space_.factors[k].size, slab = space_.strides[k];
        const bool joins_k = perturbable(space_.factors[k]);
        const bool split_k = joins_k && space_.metric_kinds[k] != FactorKind::categorical;
        // Two pieces a thread: one that ends early takes another.
        const StateIndex pieces = o_.jobs <= 1 ? 1 : std::min<StateIndex>(2 * arena_threads(o_.jobs), n);
        const auto cut = [&](StateIndex c) { return c * n / pieces; };
        run(pieces, 1, [&](StateIndex begin, StateIndex end) {
            for (StateIndex c = begin; c < end; ++c) {
                const StateIndex v0 = cut(c), v1 = cut(c + 1);
                for (std::size_t j = k + 1; j < space_.factors.size(); ++j) {
                    if (!perturbable(space_.factors[j])) continue;
                    const StateIndex group = space_.factors[j].size * space_.strides[j];
                    join_along(j, {v0 * slab / group, v1 * slab / group, 0, space_.factors[j].size, true});
                }
                if (split_k) join_along(k, {0, 1, v0, v1, false});
            }
        });
        if (!joins_k) return;
        if (!split_k) return join_along(k, {0, 1, 0, n, true});
        for (StateIndex c = 1; c < pieces; ++c) join_along(k, {0, 1, cut(c) - 1, cut(c) + 1, false});
        if (space_.metric_kinds[k] == FactorKind::cyclic && n > 2) join_along(k, {0, 1, 0, 0, true});
    }

    // Numbers the roots in index order, in place, in one ascending pass: a
    // state's parent is lower, so already holds its root's label.
    static constexpr StateIndex kProgressEvery = (StateIndex{1} << 20) - 1;

    void label_regions() {
        StateArray<std::uint32_t>& region = atlas_.region;
        region.reserve(space_.size);
        for (StateIndex s = 0; s < space_.size; ++s) region.push_back(static_cast<std::uint32_t>(s));
        join_all();
        std::size_t roots = 0;  // counted first, so that the regions take no more than they need
        for (StateIndex s = 0; s < space_.size; ++s) roots += valid(s) && region[s] == s;
        atlas_.regions.reserve(roots);
        for (StateIndex s = 0; s < space_.size; ++s) {
            if (o_.progress && (s & kProgressEvery) == 0)
                o_.progress("labelling the regions", s, space_.size, "states");
            if (!valid(s)) {
                region[s] = kNone;
                continue;
            }
            if (region[s] == s) {
                region[s] = static_cast<std::uint32_t>(atlas_.regions.size());
                atlas_.regions.push_back({s, action(s), 0, std::nullopt});
            } else {
                region[s] = region[region[s]];
            }
            AtlasRegion& r = atlas_.regions[region[s]];
            ++r.size;
            if (!o_.stream) r.offer_rho(atlas_.rho[s]);
        }
    }

    const Space& space_;
    Policy& policy_;
    const AtlasOptions& o_;
    tbb::task_arena arena_;  // started at its first use: never with one job
    StateArray<A> action_;
    Atlas atlas_;
};

}  // namespace

namespace {

std::uint64_t cell_bytes(bool compact) { return 2 * (compact ? sizeof(CompactCandidate) : sizeof(WideCandidate)); }

}  // namespace

std::uint64_t atlas_memory_bytes(const Space& space, std::size_t actions, std::size_t atlases) {
    const std::uint64_t transform = cell_bytes(choose_transform(space, static_cast<std::int64_t>(actions), 0).compact);
    const std::uint64_t arrays = sizeof(std::int16_t) + 3 * sizeof(std::uint32_t);
    return space.size *
           ((std::max<std::size_t>(atlases, 1) - 1) * arrays + std::max(sizeof(std::int16_t) + transform, arrays));
}

std::uint64_t streamed_atlas_memory_bytes(const Space& space, std::size_t actions, std::uint64_t slab_bytes,
                                          unsigned jobs) {
    const TransformChoice t = choose_transform(space, static_cast<std::int64_t>(actions), slab_bytes);
    const std::uint64_t action = actions > 0 && actions <= 255 ? 1 : 2, cell = cell_bytes(t.compact);
    const SlabPlan& plan = t.plan;
    const std::uint64_t held = plan.slabs == 1 ? space.size * cell
                                               : static_cast<std::uint64_t>(arena_threads(jobs)) * cell *
                                                     std::max(plan.slab, plan.slabs * plan.width);
    return space.size * action + std::max<std::uint64_t>(held, space.size * sizeof(std::uint32_t));
}

// Counted in an array where the distances are few (a map insertion a state
// costs most of a second at 10^8 states), in a map past it. The array grows to
// the largest distance met: a small space neither clears nor scans 2^20 counts.
void RhoCounter::add(std::uint32_t rho) {
    constexpr std::size_t kDense = 1 << 20;
    if (rho == kNone) {
        ++none_;
    } else if (rho < kDense) {
        if (rho >= dense_.size()) dense_.resize(std::min(kDense, std::max<std::size_t>(rho + 1, 2 * dense_.size())));
        ++dense_[rho];
    } else {
        ++sparse_[rho];
    }
}

RhoHistogram RhoCounter::histogram() const {
    RhoHistogram h;
    for (std::size_t rho = 0; rho < dense_.size(); ++rho)
        if (dense_[rho]) h.counts.emplace_back(static_cast<Distance>(rho), dense_[rho]);
    h.counts.insert(h.counts.end(), sparse_.begin(), sparse_.end());
    h.none = none_;
    return h;
}

RhoHistogram rho_histogram(const Atlas& atlas) {
    RhoCounter counter;
    for (std::size_t s = 0; s < atlas.rho.size(); ++s)
        if (atlas.action[s] >= 0) counter.add(atlas.rho[s]);
    return counter.histogram();
}

Atlas compute_atlas(const Space& space, Policy& policy, const AtlasOptions& options) {
    if (options.stream && options.actions > 0 && options.actions <= 255)
        return AtlasBuilder<std::uint8_t>(space, policy, options).build();
    return AtlasBuilder<std::int16_t>(space, policy, options).build();
}

}  // namespace rrcf
