#pragma once
// What the region search and the metric walk share
// (private to src/): the set of states seen, Dial's bucket queue, and the
// limits both check.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <unordered_set>
#include <vector>

#include "rrcf/search.hpp"

namespace rrcf {

// A bitset over the state index when it fits comfortably (at most half the
// memory budget, so that a budget is honoured before the bitset is allocated),
// a hash set, which grows with the states seen, otherwise.
class VisitedSet {
public:
    static constexpr StateIndex kDenseLimit = StateIndex{1} << 36;  // 8 GiB of bits at most
    VisitedSet(StateIndex space_size, std::optional<std::uint64_t> budget)
        : dense_(space_size <= kDenseLimit && bitset_bytes(space_size) <= budget.value_or(~std::uint64_t{0}) / 2) {
        if (dense_) bits_.assign(space_size / 64 + 1, 0);
    }
    static std::uint64_t bitset_bytes(StateIndex space_size) { return 8 * (space_size / 64 + 1); }
    bool dense() const { return dense_; }
    bool contains(StateIndex s) const { return dense_ ? (bits_[s >> 6] >> (s & 63)) & 1 : hashed_.count(s) != 0; }
    // True when s was not in the set.
    bool insert(StateIndex s) {
        if (!dense_) return hashed_.insert(s).second;
        std::uint64_t& w = bits_[s >> 6];
        const std::uint64_t bit = std::uint64_t{1} << (s & 63);
        if (w & bit) return false;
        w |= bit;
        return true;
    }
    // The dense set without the dense/hashed test: the hot loop's variant.
    bool contains_dense(StateIndex s) const { return (bits_[s >> 6] >> (s & 63)) & 1; }
    bool insert_dense(StateIndex s) {
        std::uint64_t& w = bits_[s >> 6];
        const std::uint64_t bit = std::uint64_t{1} << (s & 63);
        const bool fresh = !(w & bit);
        w |= bit;
        return fresh;
    }
    std::uint64_t memory_bytes() const { return 8 * bits_.capacity() + 32 * hashed_.size(); }
    // The bit words (dense) or the states, for a continuation; the set is left empty.
    std::vector<std::uint64_t> release() {
        if (dense_) return std::move(bits_);
        std::vector<std::uint64_t> states(hashed_.begin(), hashed_.end());
        std::sort(states.begin(), states.end());
        hashed_.clear();
        return states;
    }
    // A continuation saved under another budget may hold the other representation:
    // it is converted, since the search's threading follows this set's.
    void restore(bool dense, std::vector<std::uint64_t> data, StateIndex space_size) {
        if (dense) {
            const StateSet saved = StateSet::from_parts(space_size, true, std::move(data));
            if (dense_) {
                bits_ = saved.data();
            } else {
                saved.for_each([&](StateIndex s) { hashed_.insert(s); });
            }
            return;
        }
        for (StateIndex s : data) {
            if (s >= space_size) throw std::invalid_argument("a visited state outside the space");
            insert(s);
        }
    }
    bool contains_atomic(StateIndex s) {
        return (std::atomic_ref<std::uint64_t>(bits_[s >> 6]).load(std::memory_order_relaxed) >> (s & 63)) & 1;
    }
    bool insert_atomic(StateIndex s) {
        const std::uint64_t bit = std::uint64_t{1} << (s & 63);
        return !(std::atomic_ref<std::uint64_t>(bits_[s >> 6]).fetch_or(bit, std::memory_order_relaxed) & bit);
    }

private:
    bool dense_;
    std::vector<std::uint64_t> bits_;
    std::unordered_set<StateIndex> hashed_;
};

// Dial's queue: entries always lie within [current, current + max_step], so a
// ring of max_step + 1 buckets holds each distance in its own slot.
class BucketQueue {
public:
    explicit BucketQueue(Distance max_step) : ring_(max_step + 1) {}
    void push(Distance d, std::uint64_t e) {
        ring_[d % ring_.size()].push_back(e);
        ++size_;
    }
    std::size_t slots() const { return ring_.size(); }
    std::uint64_t memory_bytes() const {
        std::uint64_t n = spare_.capacity();
        for (const auto& b : ring_) n += b.capacity();
        return 8 * n;
    }
    // Takes the entries (moved when the slot is empty, else copied; `entries` ends empty).
    void append(std::size_t slot, std::vector<std::uint64_t>& entries) {
        size_ += entries.size();
        if (ring_[slot].empty())
            ring_[slot].swap(entries);
        else
            ring_[slot].insert(ring_[slot].end(), entries.begin(), entries.end());
        entries.clear();
    }
    // Moves `current` to the nearest non-empty bucket; false when all are empty.
    bool advance(Distance& current) const {
        if (size_ == 0) return false;
        while (ring_[current % ring_.size()].empty()) ++current;
        return true;
    }
    // The bucket's entries; the bucket is left with a spare vector's memory.
    std::vector<std::uint64_t> take(Distance current) {
        std::vector<std::uint64_t> layer;
        layer.swap(ring_[current % ring_.size()]);
        size_ -= layer.size();
        spare_.clear();
        ring_[current % ring_.size()].swap(spare_);
        return layer;
    }
    // Every entry with its distance, the ring read from `current` on.
    std::vector<Continuation::Bucket> buckets(Distance current) const {
        std::vector<Continuation::Bucket> out;
        for (std::size_t k = 0; k < ring_.size(); ++k)
            if (const auto& b = ring_[(current + k) % ring_.size()]; !b.empty()) out.push_back({current + k, b});
        return out;
    }
    // Hands back a processed layer's memory, so big layers are not reallocated.
    void recycle(std::vector<std::uint64_t>&& layer) {
        if (layer.capacity() > spare_.capacity()) spare_ = std::move(layer);
    }

private:
    std::vector<std::vector<std::uint64_t>> ring_;
    std::vector<std::uint64_t> spare_;
    std::size_t size_ = 0;
};

// The limits outside the search's own counts: a signal ("interrupted") and the clock ("time").
inline std::optional<StopReason> interrupt_or_time(const SearchOptions& opt,
                                                   std::chrono::steady_clock::time_point started) {
    if (opt.interrupt && opt.interrupt->load(std::memory_order_relaxed)) return StopReason::interrupted;
    if (opt.time_limit_s &&
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count() >= *opt.time_limit_s)
        return StopReason::time;
    return std::nullopt;
}

}  // namespace rrcf
