// The atlas in four steps: ask the policy every valid state; label the regions
// with a union-find over the neighbour edges of equal action; a distance
// transform, factor by factor, carrying per state the two nearest states of
// distinct actions; read rho and the nearest state off it.
//
// Why the transform is exact: every metric is a sum of per-factor terms, so the
// nearest state differing in factors 0..j is the nearest, along factor j, of the
// nearest differing in factors 0..j-1 (one pass per factor, as Felzenszwalb and
// Huttenlocher's L1 transforms). Keeping the two nearest of distinct actions, by
// (distance, index), is enough: the nearest with an action other than a is one
// of them, for every a, and the two of a union are among the two of its parts.
#include "rrcf/atlas.hpp"

#include "core/huge_pages.hpp"
#include "core/threads.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <stdexcept>

namespace rrcf {

namespace {

constexpr std::uint32_t kNone = Atlas::kNone;
constexpr std::int16_t kNoAction = -2;   // an empty candidate (-1 marks invalid states)
constexpr StateIndex kBlockLines = 256;  // lines swept together (their rows: 256 x 20 bytes each)

// Packed: 10 bytes, so a state's two cost 20 bytes, not 24 (the transform's
// array is most of the atlas' memory, and its traffic; x86 loads unaligned
// words at no cost).
struct __attribute__((packed)) Candidate {
    std::uint32_t d = kNone;
    std::uint32_t state = kNone;
    std::int16_t action = kNoAction;
    bool operator<(const Candidate& o) const { return d != o.d ? d < o.d : state < o.state; }
};
static_assert(sizeof(Candidate) == 10);

// The two nearest states of distinct actions, nearest first.
struct Nearest {
    Candidate first, second;

    void merge(const Candidate& c) {
        if (c.d == kNone) return;
        if (c.action == first.action) {
            if (c < first) first = c;
        } else if (c.action == second.action) {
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
        for (Candidate c : {n.first, n.second})
            if (c.d != kNone) {
                c.d += w;
                merge(c);
            }
    }
};

// The cells of factor j's lines: line `l` (0 <= l < size / n) holds states
// base(l) + p * stride for p in 0..n-1.
// They are swept in blocks of up to kBlockLines consecutive lines of one group
// (the same l / stride), whose cells at position p are contiguous from
// base(first) + p * stride: stepping p outside and the lines inside reads
// memory in runs, not a cell a stride apart.
struct Lines {
    StateIndex stride, n, count;
    StateIndex base(StateIndex l) const { return (l / stride) * n * stride + l % stride; }
    StateIndex width() const { return std::min(stride, kBlockLines); }
    StateIndex per_group() const { return (stride + width() - 1) / width(); }
    StateIndex blocks() const { return count / stride * per_group(); }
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

void check_fits(const Space& space) {
    if (space.size > kMaxAtlasStates)
        throw std::invalid_argument("the space has " + std::to_string(space.size) + " states; an atlas holds at most " +
                                    std::to_string(kMaxAtlasStates));
    std::uint64_t widest = 0;  // the largest distance in a slice
    for (std::size_t j = 0; j < space.factors.size(); ++j) {
        const Factor& f = space.factors[j];
        if (f.frozen || f.size < 2) continue;
        std::uint64_t far = space.metric_kinds[j] == FactorKind::numeric       ? f.size - 1
                            : space.metric_kinds[j] == FactorKind::categorical ? 1
                                                                               : f.size / 2;
        if (__builtin_mul_overflow(far, f.weight, &far) || __builtin_add_overflow(widest, far, &widest) ||
            widest >= kNone - 1)
            throw std::invalid_argument("distances in this space pass 2^32 - 2: too far for an atlas");
    }
}

class AtlasBuilder {
public:
    AtlasBuilder(const Space& space, Policy& policy, const AtlasOptions& o) : space_(space), policy_(policy), o_(o) {}

    Atlas build() {
        check_fits(space_);
        auto started = std::chrono::steady_clock::now();
        const auto lap = [&started] {
            const auto now = std::chrono::steady_clock::now();
            const double s = std::chrono::duration<double>(now - started).count();
            started = now;
            return s;
        };
        if (!ask_policy()) return interrupted();
        atlas_.ask_s = lap();
        label_regions();
        atlas_.label_s = lap();
        if (!transform()) return interrupted();
        read_rho();
        atlas_.transform_s = lap();
        return std::move(atlas_);
    }

private:
    bool stop() const { return o_.interrupt && o_.interrupt->load(std::memory_order_relaxed); }
    Atlas interrupted() {
        atlas_.interrupted = true;
        return std::move(atlas_);
    }
    bool valid(StateIndex s) const { return atlas_.action[s] >= 0; }

    bool ask_policy() {
        atlas_.action.assign(space_.size, -1);
        std::vector<StateIndex> states;
        std::vector<ActionId> actions;
        const std::size_t batch = std::max<std::size_t>(o_.batch_size, 1);
        for (StateIndex next = 0; next < space_.size;) {
            if (stop()) return false;
            states.clear();
            for (; next < space_.size && states.size() < batch; ++next)
                if (!o_.validity || o_.validity->valid(next)) states.push_back(next);
            actions.resize(states.size());
            policy_.act(states, actions);
            for (std::size_t i = 0; i < states.size(); ++i) {
                if (actions[i] < 0 || actions[i] > 32767)
                    throw std::invalid_argument("the policy answered action " + std::to_string(actions[i]) +
                                                "; an atlas holds actions 0..32767");
                atlas_.action[states[i]] = static_cast<std::int16_t>(actions[i]);
            }
            atlas_.valid_states += states.size();
            if (o_.progress) o_.progress("asking the policy", next, space_.size);
        }
        return true;
    }

    // Union-find with the smaller index as root, so that a root is its
    // component's lowest state and the labels follow the index.
    std::uint32_t find(std::uint32_t s) {
        std::vector<std::uint32_t>& parent = atlas_.region;
        while (parent[s] != s) s = parent[s] = parent[parent[s]];
        return s;
    }
    void join(StateIndex a, StateIndex b) {
        if (!valid(a) || !valid(b) || atlas_.action[a] != atlas_.action[b]) return;
        const std::uint32_t ra = find(static_cast<std::uint32_t>(a)), rb = find(static_cast<std::uint32_t>(b));
        if (ra != rb) atlas_.region[std::max(ra, rb)] = std::min(ra, rb);
    }

    // The edges of factor j: numeric and cyclic neighbours in line order, and
    // among a categorical factor's values a chain through those of one action
    // (a clique and a chain connect the same states).
    void join_along(std::size_t j) {
        const Lines L = lines_of(space_, j);
        const FactorKind kind = space_.metric_kinds[j];
        std::vector<StateIndex> last_of_action;
        std::vector<std::int16_t> touched;
        if (kind != FactorKind::categorical) {
            for (StateIndex b = 0; b < L.blocks(); ++b) {
                const auto [first, lines] = L.block(b);
                const StateIndex start = L.base(first);
                for (StateIndex p = 0; p + 1 < L.n; ++p)
                    for (StateIndex i = 0; i < lines; ++i)
                        join(start + p * L.stride + i, start + (p + 1) * L.stride + i);
                if (kind == FactorKind::cyclic && L.n > 2)
                    for (StateIndex i = 0; i < lines; ++i) join(start + (L.n - 1) * L.stride + i, start + i);
            }
            return;
        }
        for (StateIndex l = 0; l < L.count; ++l) {
            const StateIndex base = L.base(l);
            for (StateIndex p = 0; p < L.n; ++p) {
                const StateIndex s = base + p * L.stride;
                if (!valid(s)) continue;
                const auto a = static_cast<std::size_t>(atlas_.action[s]);
                if (a >= last_of_action.size()) last_of_action.resize(a + 1, kNone);
                if (last_of_action[a] != kNone) join(last_of_action[a], s);
                if (last_of_action[a] == kNone) touched.push_back(static_cast<std::int16_t>(a));
                last_of_action[a] = s;
            }
            for (std::int16_t a : touched) last_of_action[static_cast<std::size_t>(a)] = kNone;
            touched.clear();
        }
    }

    void label_regions() {
        std::vector<std::uint32_t>& region = atlas_.region;
        region.resize(space_.size);
        for (StateIndex s = 0; s < space_.size; ++s) region[s] = static_cast<std::uint32_t>(s);
        for (std::size_t j = 0; j < space_.factors.size(); ++j)
            if (!space_.factors[j].frozen && space_.factors[j].size > 1) join_along(j);
        // Roots are the lowest states: one ascending pass points every state at
        // its root, a second numbers the roots in order (in place).
        for (StateIndex s = 0; s < space_.size; ++s) region[s] = region[region[s]];
        for (StateIndex s = 0; s < space_.size; ++s) {
            if (!valid(s)) {
                region[s] = kNone;
            } else if (region[s] == s) {
                region[s] = static_cast<std::uint32_t>(atlas_.regions.size());
                atlas_.regions.push_back({s, atlas_.action[s], 0, std::nullopt});
            } else {
                region[s] = region[region[s]];
            }
            if (valid(s)) ++atlas_.regions[region[s]].size;
        }
    }

    // Lines first, first + 1, ..., first + count - 1 of one block (see Lines).
    void sweep_lines(std::size_t j, const Lines& L, StateIndex first, StateIndex count) {
        const std::uint32_t w = static_cast<std::uint32_t>(space_.factors[j].weight);
        Nearest* const start = nearest_.data() + L.base(first);
        const auto row = [&](StateIndex p) { return start + p * L.stride; };
        const auto step = [&](StateIndex to, StateIndex from) {
            Nearest *t = row(to), *f = row(from);
            for (StateIndex i = 0; i < count; ++i) t[i].merge_shifted(f[i], w);
        };
        switch (space_.metric_kinds[j]) {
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
                    Nearest line;
                    for (StateIndex p = 0; p < L.n; ++p) line.merge_shifted(row(p)[i], 0);
                    for (StateIndex p = 0; p < L.n; ++p) row(p)[i].merge_shifted(line, w);
                }
                break;
        }
    }

    bool transform() {
        nearest_.assign(space_.size, Nearest{});
        for (StateIndex s = 0; s < space_.size; ++s)
            if (valid(s)) nearest_[s].first = {0, static_cast<std::uint32_t>(s), atlas_.action[s]};
        std::vector<std::size_t> passes;
        for (std::size_t j = 0; j < space_.factors.size(); ++j)
            if (!space_.factors[j].frozen && space_.factors[j].size > 1) passes.push_back(j);
        tbb::task_arena arena(arena_threads(o_.jobs));
        for (std::size_t i = 0; i < passes.size(); ++i) {
            if (stop()) return false;
            const Lines L = lines_of(space_, passes[i]);
            // A block's rows stay in cache between its forward and backward sweeps.
            arena.execute([&] {
                tbb::parallel_for(
                    tbb::blocked_range<StateIndex>(0, L.blocks(), std::max<StateIndex>(1, 4096 / L.width())),
                    [&](const auto& r) {
                        for (StateIndex b = r.begin(); b < r.end(); ++b) {
                            const auto [first, lines] = L.block(b);
                            sweep_lines(passes[i], L, first, lines);
                        }
                    });
            });
            if (o_.progress) o_.progress("distance transform", i + 1, passes.size());
        }
        return true;
    }

    void read_rho() {
        atlas_.rho.assign(space_.size, kNone);
        atlas_.nearest.assign(space_.size, kNone);
        for (StateIndex s = 0; s < space_.size; ++s) {
            if (!valid(s)) continue;
            const Nearest& n = nearest_[s];
            const Candidate& other = n.first.action != atlas_.action[s] ? n.first : n.second;
            if (other.d == kNone) continue;
            atlas_.rho[s] = other.d;
            atlas_.nearest[s] = other.state;
            AtlasRegion& r = atlas_.regions[atlas_.region[s]];
            if (!r.min_rho || other.d < *r.min_rho) r.min_rho = other.d;
        }
        NearestArray().swap(nearest_);
    }

    const Space& space_;
    Policy& policy_;
    const AtlasOptions& o_;
    Atlas atlas_;
    using NearestArray = std::vector<Nearest, HugePageAllocator<Nearest>>;
    NearestArray nearest_;
};

}  // namespace

std::uint64_t atlas_memory_bytes(const Space& space) {
    return space.size * (sizeof(std::int16_t) + 3 * sizeof(std::uint32_t) + sizeof(Nearest));
}

Atlas compute_atlas(const Space& space, Policy& policy, const AtlasOptions& options) {
    return AtlasBuilder(space, policy, options).build();
}

}  // namespace rrcf
