// The fill: exact mode's region as a flood fill over bitsets.
//
// The region is the seed's connected component among the valid states choosing
// its action, and the boundary is every valid state next to it choosing another;
// neither depends on the order the states are met, so there is no need for the
// metric order of the bucket queue. States are handled a word of 64 consecutive
// indices at a time. A unit perturbation along a factor of stride s moves a set
// of states of one word by s bit positions, so the neighbours of a word's new
// region states are a few shifted and masked words ("moves"); those that land in
// the same word are filled at once, the others are offered to their word.
//
// Words with offered states are marked pending and swept in index order,
// alternately ascending and descending, so a region grown toward higher (or lower)
// indices is filled in one sweep. With jobs > 1 the index is cut into chunks and
// the pending chunks of a sweep are filled in parallel: a word is only ever filled
// by the task of its chunk, and other tasks offer it states with atomic ORs.
//
// Each valid state met is asked once, so the counts are those of the bucket queue.
#include "core/region_fill.hpp"

#include "core/certify.hpp"
#include "core/frontier.hpp"
#include "core/threads.hpp"
#include "rrcf/state_array.hpp"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <chrono>
#include <stdexcept>
#include <thread>
#include <utility>

namespace rrcf {

namespace {

constexpr std::uint64_t kAll = ~std::uint64_t{0};
// With jobs > 1, chunks of at least 2^12 states, about 256 per thread: small
// chunks let a sweep reach states offered by other chunks (measured in bench/).
constexpr std::uint64_t kChunkWordsMin = 64;
constexpr std::uint64_t kChunksPerJob = 256;
constexpr std::uint64_t kCheckEvery = 1 << 12;  // words filled between looks at the interrupt flag
}  // namespace

// In index order the nearest counterfactuals often come late, so a thread keeps
// at most this many ties at its nearest distance so far; past it, the ties are
// found again at the end from the visited and region bits, and asked again
// (policy_queries still counts distinct states).
std::size_t fill_testing::ties_kept = std::size_t{1} << 16;
std::atomic<std::uint64_t> fill_testing::ties_found_again{0};

namespace {

// Bits [a, b) of a word, clamped to 0..64.
std::uint64_t range_mask(std::int64_t a, std::int64_t b) {
    a = std::max<std::int64_t>(a, 0);
    b = std::min<std::int64_t>(b, 64);
    if (a >= b) return 0;
    const std::uint64_t below_b = b == 64 ? kAll : (std::uint64_t{1} << b) - 1;
    return below_b & ~((std::uint64_t{1} << a) - 1);
}

// One perturbable factor as the fill sees it: which bits of a word hold which of
// its values. Along the index a factor's value runs in blocks of `stride` states,
// repeating every `period` = stride * size states; a word starting at index b sees
// them from offset b mod period.
struct Axis {
    FactorKind kind = FactorKind::numeric;
    std::int64_t stride = 1, size = 2, period = 2;
    // period < 64: per value, 128 bits (two words) with bit i set iff (i mod period) / stride is that value.
    std::vector<std::array<std::uint64_t, 2>> pattern;

    Axis(FactorKind k, std::uint64_t s, std::uint64_t n)
        : kind(k), stride(static_cast<std::int64_t>(s)), size(static_cast<std::int64_t>(n)),
          period(static_cast<std::int64_t>(s * n)) {
        if (period >= 64) return;
        pattern.assign(n, {0, 0});
        for (unsigned i = 0; i < 128; ++i)
            pattern[(i % static_cast<unsigned>(period)) / static_cast<unsigned>(stride)][i / 64] |= std::uint64_t{1}
                                                                                                    << (i % 64);
    }
    // The bits of the word at `offset` whose value is `value`.
    std::uint64_t value_mask(std::uint64_t offset, std::int64_t value) const {
        if (period < 64) {  // offset < period < 64
            const auto& [low, high] = pattern[static_cast<std::size_t>(value)];
            return offset == 0 ? low : (low >> offset) | (high << (64 - offset));
        }
        const std::int64_t lo = value * stride - static_cast<std::int64_t>(offset);
        return range_mask(lo, lo + stride) | range_mask(lo + period, lo + period + stride);
    }
    // Calls f(value, mask) for the values the word at `offset` holds (a value may come twice).
    template <class F>
    void for_each_value(std::uint64_t offset, F&& f) const {
        if (period < 64) {
            for (std::int64_t v = 0; v < size; ++v) f(v, value_mask(offset, v));
            return;
        }
        const auto o = static_cast<std::int64_t>(offset);
        for (std::int64_t q = o / stride; q <= (o + 63) / stride; ++q)
            f(q >= size ? q - size : q, range_mask(q * stride - o, (q + 1) * stride - o));
    }
    // Calls move(bits, delta) for each unit perturbation of the states `from`:
    // the states bits moves to lie delta indices away.
    template <class Move>
    void moves(std::uint64_t offset, std::uint64_t from, Move&& move) const {
        switch (kind) {
            case FactorKind::numeric: {
                move(from & ~value_mask(offset, size - 1), stride);
                move(from & ~value_mask(offset, 0), -stride);
                break;
            }
            case FactorKind::cyclic: {
                const std::uint64_t first = value_mask(offset, 0), last = value_mask(offset, size - 1);
                move(from & ~last, stride);
                move(from & last, -(size - 1) * stride);
                move(from & ~first, -stride);
                move(from & first, (size - 1) * stride);
                break;
            }
            case FactorKind::categorical:
                for_each_value(offset, [&](std::int64_t v, std::uint64_t mask) {
                    if (const std::uint64_t bits = from & mask)
                        for (std::int64_t u = 0; u < size; ++u)
                            if (u != v) move(bits, (u - v) * stride);
                });
                break;
        }
    }
};

using Bits = StateArray<std::uint64_t>;

// Plain or atomic access to a shared word, by whether other threads touch it.
template <bool Shared>
struct Access {
    static std::uint64_t load(std::uint64_t& x) {  // sequentially consistent: a plain load on x86
        if constexpr (Shared) return std::atomic_ref<std::uint64_t>(x).load();
        return x;
    }
    static std::uint64_t peek(std::uint64_t& x) {  // a hint, which may be stale
        if constexpr (Shared) return std::atomic_ref<std::uint64_t>(x).load(std::memory_order_relaxed);
        return x;
    }
    static void store(std::uint64_t& x, std::uint64_t v) {
        if constexpr (Shared)
            std::atomic_ref<std::uint64_t>(x).store(v, std::memory_order_relaxed);
        else
            x = v;
    }
    static std::uint64_t fetch_or(std::uint64_t& x, std::uint64_t v) {
        if constexpr (Shared) return std::atomic_ref<std::uint64_t>(x).fetch_or(v);
        const std::uint64_t old = x;
        x |= v;
        return old;
    }
    static void clear(std::uint64_t& x, std::uint64_t v) {
        if constexpr (Shared)
            std::atomic_ref<std::uint64_t>(x).fetch_and(~v);
        else
            x &= ~v;
    }
    static std::uint64_t take(std::uint64_t& x) {
        if constexpr (Shared) return std::atomic_ref<std::uint64_t>(x).exchange(0);
        const std::uint64_t old = x;
        x = 0;
        return old;
    }
    static void flag(std::uint8_t& x) {
        if constexpr (Shared)
            std::atomic_ref<std::uint8_t>(x).store(1, std::memory_order_relaxed);
        else
            x = 1;
    }
};

// Each factor's distance term to the seed's position, by position, for factors
// of at most 2^16 values (the others computed each time): a boundary state's
// distance, the fill's most frequent sum, becomes table reads.
class SeedTerms {
public:
    SeedTerms(const Space& space, const Positions& seed) : space_(space), seed_(seed), by_factor_(seed.size()) {
        for (std::size_t j = 0; j < seed.size(); ++j)
            if (space.factors[j].size <= (1u << 16))
                for (std::uint64_t p = 0; p < space.factors[j].size; ++p)
                    by_factor_[j].push_back(factor_distance(space, j, seed[j], p));
    }
    Distance operator()(std::size_t j, std::uint64_t p) const {
        return by_factor_[j].empty() ? factor_distance(space_, j, seed_[j], p) : by_factor_[j][p];
    }

private:
    const Space& space_;
    const Positions& seed_;
    std::vector<std::vector<Distance>> by_factor_;
};

// The distances from the seed of one word's states: the word's first state in
// positions once (when one is needed), then each by adding its bit offset to the
// last factors, which takes a division only where a carry moves on.
class WordDistances {
public:
    void start(StateIndex base, const SeedTerms& terms) {
        base_ = base;
        ready_ = false;
        terms_ = &terms;
    }
    Distance of(const Space& space, unsigned bit) {
        if (!ready_) decompose(space);
        Distance d = base_distance_;
        std::uint64_t carry = bit;
        for (std::size_t j = positions_.size(); carry && j-- > 0;) {
            const std::uint64_t n = space.factors[j].size, v = positions_[j] + carry;
            carry = v < n ? 0 : v / n;  // most offsets stay inside the last factor: no division
            d -= (*terms_)(j, positions_[j]);
            d += (*terms_)(j, v - carry * n);
        }
        return d;
    }

private:
    void decompose(const Space& space) {
        positions_.resize(space.factors.size());
        base_distance_ = 0;
        StateIndex rest = base_;
        for (std::size_t j = positions_.size(); j-- > 0;) {
            const std::uint64_t n = space.factors[j].size, next = rest / n;
            positions_[j] = rest - next * n;
            rest = next;
            base_distance_ += (*terms_)(j, positions_[j]);
        }
        ready_ = true;
    }
    StateIndex base_ = 0;
    const SeedTerms* terms_ = nullptr;
    bool ready_ = false;
    Distance base_distance_ = 0;
    std::vector<std::uint64_t> positions_;
};

// What one thread's part of the fill found, merged at the end.
struct FillOutput {
    std::uint64_t asked = 0;     // valid states asked
    std::uint64_t reported = 0;  // of which added to RegionFill::asked_
    std::vector<Counterfactual> boundary, minimal;
    bool listing = true;
    bool ties_dropped = false;  // more than fill_testing::ties_kept at `nearest`: minimal is empty
    std::uint64_t boundary_size = 0;
    std::optional<Distance> nearest;
    std::optional<Distance> nearest_invalid;
    WordDistances distances;  // scratch: of the word being filled

    void add(const Counterfactual& c, std::optional<std::uint64_t> limit) {
        ++boundary_size;
        if (listing && limit && boundary.size() >= *limit) {
            listing = false;
            std::vector<Counterfactual>().swap(boundary);
        }
        if (listing) boundary.push_back(c);
        if (!nearest || c.distance < *nearest) {
            nearest = c.distance;
            minimal.clear();
            ties_dropped = false;
        }
        if (c.distance != *nearest || ties_dropped) return;
        if (minimal.size() >= fill_testing::ties_kept) {
            ties_dropped = true;
            std::vector<Counterfactual>().swap(minimal);
            return;
        }
        minimal.push_back(c);
    }
};

class RegionFill {
public:
    RegionFill(const Space& space, Policy& policy, StateIndex seed, const SearchOptions& opt)
        : space_(space), policy_(policy), seed_(seed), opt_(opt), seed_pos_(positions_of(space, seed)),
          words_(space.size / 64 + 1), visited_(words_, 0), region_(words_, 0), offered_(words_, 0),
          pending_(words_ / 64 + 1, 0) {
        if (opt.jobs > 1) {
            remote_.assign(words_, 0);
            remote_pending_.assign(pending_.size(), 0);
        }
        bitset_bytes_ = 8 * (visited_.size() + region_.size() + offered_.size() + remote_.size());
        for (std::size_t j = 0; j < space.factors.size(); ++j)
            if (perturbable(space.factors[j]))
                axes_.emplace_back(space.metric_kinds[j], space.strides[j], space.factors[j].size);
        const std::uint64_t jobs = std::max(1u, opt.jobs);
        // Chunks are whole words of pending bits (64 words at least); one thread sweeps a single chunk.
        std::uint64_t chunk_words = std::max<std::uint64_t>(64, std::bit_ceil(words_));
        if (jobs > 1) chunk_words = std::max(kChunkWordsMin, std::bit_ceil(words_ / (kChunksPerJob * jobs)));
        chunk_shift_ = static_cast<unsigned>(std::countr_zero(chunk_words));
        flagged_.assign(((words_ - 1) >> chunk_shift_) + 1, 0);
    }

    Explanation run();

private:
    // The steps of run(): the seed, sweeps until nothing is pending, what was found.
    void start_from_seed();
    void sweep_pending(bool ascending);
    template <bool Shared>
    void flag(std::uint64_t chunk);
    template <bool Shared>
    void sweep(std::uint64_t chunk, bool ascending, FillOutput& out);
    template <bool Shared>
    void fill_word(std::uint64_t w, bool remote, FillOutput& out);
    template <bool Shared>
    std::uint64_t ask(std::uint64_t w, std::uint64_t states, FillOutput& out);
    std::uint64_t ask_each(std::uint64_t w, std::uint64_t states, FillOutput& out);
    template <bool Shared>
    std::uint64_t spread(std::uint64_t w, std::uint64_t from, const std::uint64_t* offsets);
    template <bool Shared>
    void offer(std::uint64_t w, std::uint64_t states, std::uint64_t from);
    void gather(Explanation& ex);
    void find_ties(Explanation& ex, Distance nearest);
    std::optional<StopReason> should_stop();
    bool keep_going(FillOutput& out);
    void halt(StopReason why);
    Distance distance_from_seed(StateIndex s) const;

    const Space& space_;
    Policy& policy_;
    StateIndex seed_;
    const SearchOptions& opt_;
    Positions seed_pos_;
    SeedTerms seed_terms_{space_, seed_pos_};  // after seed_pos_, which it reads
    ActionId seed_action_ = 0;
    std::vector<Axis> axes_;
    std::uint64_t words_;
    Bits visited_;                       // states met (asked, or judged invalid)
    std::vector<std::uint64_t> region_;  // states of the region
    // States offered to a word and not yet looked at, and the words with offers
    // (one bit each). With jobs > 1 these are only ever touched by the task of the
    // word's chunk; other chunks' tasks offer through remote_, with atomic ORs.
    Bits offered_, pending_, remote_, remote_pending_;
    std::vector<std::uint8_t> flagged_;  // chunks with a pending word
    unsigned chunk_shift_ = 0;
    std::atomic<bool> stop_{false};
    std::atomic<int> stop_reason_{-1};
    std::atomic<std::uint64_t> asked_{0};  // states asked by every thread, as of their last report
    std::thread::id caller_ = std::this_thread::get_id();
    std::uint64_t bitset_bytes_ = 0;
    std::optional<StopReason> stopped_;
    std::chrono::steady_clock::time_point started_ = std::chrono::steady_clock::now();
    FillOutput out_;  // one thread
    std::optional<tbb::task_arena> arena_;
    std::optional<tbb::enumerable_thread_specific<FillOutput>> outputs_;
};

Distance RegionFill::distance_from_seed(StateIndex s) const {
    Distance d = 0;
    for (std::size_t j = space_.factors.size(); j-- > 0;) {
        const std::uint64_t n = space_.factors[j].size;
        const std::uint64_t rest = s / n;
        d += factor_distance(space_, j, seed_pos_[j], s - rest * n);
        s = rest;
    }
    return d;
}

// Offers `states` of word w, from a word of chunk `from`; the sweep of w's chunk
// looks at them.
template <bool Shared>
inline __attribute__((always_inline)) void RegionFill::offer(std::uint64_t w, std::uint64_t states,
                                                             std::uint64_t from) {
    using A = Access<Shared>;
    states &= ~A::peek(visited_[w]);
    if (!states) return;
    const bool own = !Shared || w >> chunk_shift_ == from;
    std::uint64_t& offered = own ? offered_[w] : remote_[w];
    std::uint64_t& pending = own ? pending_[w >> 6] : remote_pending_[w >> 6];
    const std::uint64_t bit = std::uint64_t{1} << (w & 63);
    if (own) {
        offered |= states;
        if (!(pending & bit)) {
            pending |= bit;
            flag<Shared>(w >> chunk_shift_);
        }
        return;
    }
    // Offered already, or the word already pending: its task will look (these loads
    // and the task's clear-then-take are ordered, so no offer is lost).
    if ((A::load(offered) & states) == states) return;
    A::fetch_or(offered, states);
    if (!(A::load(pending) & bit) && !(A::fetch_or(pending, bit) & bit)) flag<Shared>(w >> chunk_shift_);
}

// The unit perturbations of the region states `from` of word w: those landing in
// w itself are returned, the others offered to their words.
template <bool Shared>
std::uint64_t RegionFill::spread(std::uint64_t w, std::uint64_t from, const std::uint64_t* offsets) {
    std::uint64_t own = 0;
    const std::uint64_t chunk = w >> chunk_shift_;
    auto move = [&](std::uint64_t bits, std::int64_t delta) {
        if (!bits) return;
        const std::int64_t word_shift = delta >> 6;  // floor(delta / 64)
        const unsigned bit_shift = static_cast<unsigned>(delta & 63);
        const std::uint64_t low = bits << bit_shift;
        const std::uint64_t high = bit_shift ? bits >> (64 - bit_shift) : 0;
        const std::uint64_t t = w + static_cast<std::uint64_t>(word_shift);
        if (low) t == w ? (void)(own |= low) : offer<Shared>(t, low, chunk);
        if (high) t + 1 == w ? (void)(own |= high) : offer<Shared>(t + 1, high, chunk);
    };
    for (std::size_t a = 0; a < axes_.size(); ++a) axes_[a].moves(offsets[a], from, move);
    return own;
}

// Asks the policy for `states` of word w; returns those choosing the seed's
// action and records the others as counterfactuals. A table in memory says
// which take the seed's action in one compare (Policy::action_word); only the
// others, the boundary, are then asked state by state. Counted alike.
template <bool Shared>
std::uint64_t RegionFill::ask(std::uint64_t w, std::uint64_t states, FillOutput& out) {
    std::uint64_t seed_action_bits;
    if (!opt_.validity && policy_.action_word(w, seed_action_, seed_action_bits)) {
        const std::uint64_t same = states & seed_action_bits;
        out.asked += static_cast<std::uint64_t>(std::popcount(same));
        if (states & ~same) ask_each(w, states & ~same, out);
        return same;
    }
    return ask_each(w, states, out);
}

std::uint64_t RegionFill::ask_each(std::uint64_t w, std::uint64_t states, FillOutput& out) {
    StateIndex asked[64];
    ActionId actions[64];
    std::size_t n = 0;
    for (std::uint64_t x = states; x; x &= x - 1) {
        const StateIndex s = w * 64 + static_cast<unsigned>(std::countr_zero(x));
        if (opt_.validity && !opt_.validity->valid(s)) {
            const Distance d = out.distances.of(space_, static_cast<unsigned>(s & 63));
            if (!out.nearest_invalid || d < *out.nearest_invalid) out.nearest_invalid = d;
            continue;
        }
        asked[n++] = s;
    }
    if (n == 0) return 0;
    policy_.act(std::span<const StateIndex>(asked, n), std::span<ActionId>(actions, n));
    out.asked += n;
    std::uint64_t same = 0;
    for (std::size_t i = 0; i < n; ++i) {
        if (actions[i] == seed_action_)
            same |= std::uint64_t{1} << (asked[i] & 63);
        else
            out.add({asked[i], actions[i], out.distances.of(space_, static_cast<unsigned>(asked[i] & 63))},
                    opt_.boundary_limit);
    }
    return same;
}

// Looks at the states offered to word w, and fills the word from them: the
// region states found spread to their neighbours, in this word at once.
template <bool Shared>
void RegionFill::fill_word(std::uint64_t w, bool remote, FillOutput& out) {
    using A = Access<Shared>;
    std::uint64_t fresh = std::exchange(offered_[w], 0);
    if (Shared && remote) fresh |= A::take(remote_[w]);
    fresh &= ~A::peek(visited_[w]);
    if (!fresh) return;
    std::uint64_t offsets[64];  // a factor of one value is no axis, so 63 bits of index hold at most 63 axes
    const StateIndex base = w * 64;
    for (std::size_t a = 0; a < axes_.size(); ++a) offsets[a] = base % static_cast<std::uint64_t>(axes_[a].period);
    out.distances.start(base, seed_terms_);
    while (fresh) {
        A::store(visited_[w], A::peek(visited_[w]) | fresh);
        const std::uint64_t same = ask<Shared>(w, fresh, out);
        region_[w] |= same;
        fresh = spread<Shared>(w, same, offsets) & ~A::peek(visited_[w]);
    }
}

// Fills the pending words of one chunk in index order.
template <bool Shared>
void RegionFill::sweep(std::uint64_t chunk, bool ascending, FillOutput& out) {
    using A = Access<Shared>;
    const std::uint64_t first = (chunk << chunk_shift_) >> 6;
    const std::uint64_t end = std::min<std::uint64_t>(((chunk + 1) << chunk_shift_) >> 6, pending_.size());
    std::uint64_t filled = 0;
    if (!keep_going(out)) return;  // at each chunk too: with jobs > 1 a chunk may hold fewer words than a check
    for (std::uint64_t i = 0; i < end - first; ++i) {
        const std::uint64_t p = ascending ? first + i : end - 1 - i;
        for (std::uint64_t bits; (bits = pending_[p] | (Shared ? A::load(remote_pending_[p]) : 0)) != 0;) {
            const unsigned b = ascending ? static_cast<unsigned>(std::countr_zero(bits))
                                         : 63 - static_cast<unsigned>(std::countl_zero(bits));
            const std::uint64_t bit = std::uint64_t{1} << b;
            pending_[p] &= ~bit;
            const bool remote = Shared && (A::load(remote_pending_[p]) & bit);
            if (remote) A::clear(remote_pending_[p], bit);
            fill_word<Shared>(p * 64 + b, remote, out);
            if (++filled % kCheckEvery == 0 && !keep_going(out)) return;
        }
        if (stop_.load(std::memory_order_relaxed)) return;
    }
}

// Between words: an interrupt, or lists past the memory bound, stop every
// thread (nothing is certified then); the calling thread tells the progress display.
bool RegionFill::keep_going(FillOutput& out) {
    if (opt_.interrupt && opt_.interrupt->load(std::memory_order_relaxed)) halt(StopReason::interrupted);
    const std::uint64_t lists = sizeof(Counterfactual) * (out.boundary.capacity() + out.minimal.capacity());
    if (opt_.max_memory && bitset_bytes_ + std::max(1u, opt_.jobs) * lists > *opt_.max_memory) halt(StopReason::memory);
    asked_.fetch_add(out.asked - out.reported, std::memory_order_relaxed);
    out.reported = out.asked;
    if (opt_.progress && std::this_thread::get_id() == caller_) {
        const std::uint64_t asked = 1 + asked_.load(std::memory_order_relaxed);
        opt_.progress({asked, asked, 0, false});
    }
    return !stop_.load(std::memory_order_relaxed);
}

void RegionFill::halt(StopReason why) {
    int none = -1;
    stop_reason_.compare_exchange_strong(none, static_cast<int>(why));
    stop_ = true;
}

// A chunk has a new pending word: it is swept in the next sweep (or, ahead of
// the sweep in progress, in this one).
template <bool Shared>
void RegionFill::flag(std::uint64_t chunk) {
    Access<Shared>::flag(flagged_[chunk]);
}

// One sweep over the chunks flagged since the last: one thread, or their tasks in parallel.
void RegionFill::sweep_pending(bool ascending) {
    std::vector<std::uint64_t> chunks;
    for (std::uint64_t c = 0; c < flagged_.size(); ++c)
        if (flagged_[c]) {
            flagged_[c] = 0;
            chunks.push_back(c);
        }
    if (!ascending) std::reverse(chunks.begin(), chunks.end());
    if (!arena_) {
        for (std::uint64_t c : chunks) sweep<false>(c, ascending, out_);
        return;
    }
    arena_->execute([&] {
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, chunks.size(), 1), [&](const auto& r) {
            for (std::size_t i = r.begin(); i < r.end(); ++i) sweep<true>(chunks[i], ascending, outputs_->local());
        });
    });
}

std::optional<StopReason> RegionFill::should_stop() {
    if (opt_.progress) {
        std::uint64_t asked = out_.asked;
        if (outputs_)
            for (const FillOutput& o : *outputs_) asked += o.asked;
        opt_.progress({1 + asked, 1 + asked, 0, false});
    }
    if (stop_) return static_cast<StopReason>(stop_reason_.load());
    return interrupt_or_time(opt_, started_);
}

// The seed alone: its action is what the region keeps; its neighbours are offered.
void RegionFill::start_from_seed() {
    StateIndex one[1] = {seed_};
    ActionId action[1] = {0};
    policy_.act(one, action);
    seed_action_ = action[0];
    const std::uint64_t w = seed_ / 64, bit = std::uint64_t{1} << (seed_ & 63);
    visited_[w] |= bit;
    region_[w] |= bit;
    std::uint64_t offsets[64];
    for (std::size_t a = 0; a < axes_.size(); ++a) offsets[a] = (w * 64) % static_cast<std::uint64_t>(axes_[a].period);
    offer<false>(w, spread<false>(w, bit, offsets), w >> chunk_shift_);
}

Explanation RegionFill::run() {
    start_from_seed();
    if (opt_.jobs > 1) {
        arena_.emplace(arena_threads(opt_.jobs));
        outputs_.emplace();
    }
    for (bool ascending = true; std::find(flagged_.begin(), flagged_.end(), 1) != flagged_.end();
         ascending = !ascending) {
        sweep_pending(ascending);
        if ((stopped_ = should_stop())) break;
    }
    Explanation ex;
    ex.mode = Mode::exact;
    ex.cf_search = opt_.cf_search;
    ex.seed = seed_;
    ex.seed_action = seed_action_;
    ex.stopped = stopped_;
    gather(ex);
    ex.stats.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
    return ex;
}

// Merges what the threads found into the explanation and states what it proves.
void RegionFill::gather(Explanation& ex) {
    std::vector<FillOutput*> parts{&out_};
    if (outputs_)
        for (FillOutput& o : *outputs_) parts.push_back(&o);
    SearchEnd end;
    bool listing = true;
    std::uint64_t listed = 0;
    for (FillOutput* o : parts) {
        ex.stats.opened += o->asked;
        ex.boundary_size += o->boundary_size;
        listing = listing && o->listing;
        listed += o->boundary.size();
        if (o->nearest && (!end.nearest || *o->nearest < *end.nearest)) end.nearest = o->nearest;
        if (o->nearest_invalid && (!end.nearest_invalid || *o->nearest_invalid < *end.nearest_invalid))
            end.nearest_invalid = o->nearest_invalid;
    }
    ex.boundary_listed = listing && !(opt_.boundary_limit && listed > *opt_.boundary_limit);
    bool ties_dropped = false;
    for (FillOutput* o : parts) {
        if (ex.boundary_listed) ex.boundary.insert(ex.boundary.end(), o->boundary.begin(), o->boundary.end());
        if (o->nearest && o->nearest == end.nearest) {
            ex.minimal.insert(ex.minimal.end(), o->minimal.begin(), o->minimal.end());
            ties_dropped = ties_dropped || o->ties_dropped;
        }
        *o = FillOutput{};
    }
    if (ties_dropped) find_ties(ex, *end.nearest);
    ex.stats.opened += 1;                                          // the seed
    ex.stats.visited = ex.stats.policy_queries = ex.stats.opened;  // distinct states, asked again or not
    std::uint64_t region_size = 0;
    for (std::uint64_t word : region_) region_size += static_cast<std::uint64_t>(std::popcount(word));
    if (region_size > space_.size / 64 + 1024) {  // as dense as StateSet would have made it
        ex.region = StateSet::from_parts(space_.size, true, std::move(region_));
    } else {
        ex.region = StateSet(space_.size);
        for (std::uint64_t w = 0; w < words_; ++w)
            for (std::uint64_t x = region_[w]; x; x &= x - 1)
                ex.region.insert(w * 64 + static_cast<unsigned>(std::countr_zero(x)));
    }
    end.cut_short = stopped_.has_value();
    end.settled_below = end.cut_short ? 0 : ~Distance{0};
    certify(ex, end);
}

// Every counterfactual at `nearest`, from the bits: the states met, not in the
// region, valid, at that distance. Each was asked already, and is asked again.
void RegionFill::find_ties(Explanation& ex, Distance nearest) {
    fill_testing::ties_found_again.fetch_add(1, std::memory_order_relaxed);
    ex.minimal.clear();
    std::vector<StateIndex> ties;
    for (std::uint64_t w = 0; w < words_; ++w)
        for (std::uint64_t x = visited_[w] & ~region_[w]; x; x &= x - 1) {
            const StateIndex s = w * 64 + static_cast<unsigned>(std::countr_zero(x));
            if (distance_from_seed(s) == nearest && !(opt_.validity && !opt_.validity->valid(s))) ties.push_back(s);
        }
    std::vector<ActionId> actions(ties.size());
    policy_.act(ties, actions);
    ex.minimal.reserve(ties.size());
    for (std::size_t i = 0; i < ties.size(); ++i) ex.minimal.push_back({ties[i], actions[i], nearest});
}

}  // namespace

std::optional<std::string> fill_refusal(const Space& space, const SearchOptions& opt) {
    const std::uint64_t bytes = (opt.jobs > 1 ? 4 : 3) * VisitedSet::bitset_bytes(space.size);
    if (opt.mode != Mode::exact) return "a mode other than exact";
    if (opt.max_distance || opt.max_depth) return "a distance or depth bound";
    if (opt.max_expanded || opt.max_policy_queries) return "a count budget";
    if (opt.time_limit_s) return "a time limit";
    if (opt.keep_continuation) return "a checkpoint";
    if (space.size > VisitedSet::kDenseLimit) return "a space of more than 2^36 states";
    if (bytes > opt.max_memory.value_or(~std::uint64_t{0}) / 2)
        return "bitsets of " + std::to_string(bytes) + " bytes, over half the memory bound";
    return std::nullopt;
}

bool fill_applies(const Space& space, const SearchOptions& opt) { return !fill_refusal(space, opt); }

Explanation fill_region(const Space& space, Policy& policy, StateIndex seed, const SearchOptions& opt) {
    return RegionFill(space, policy, seed, opt).run();
}

}  // namespace rrcf
