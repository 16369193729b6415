#pragma once
// A set of state indices that stays small: a list while it is sparse, a bitset
// over the whole index once a list would take more memory than the bitset.
#include <algorithm>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <vector>

#include "rrcf/space.hpp"

namespace rrcf {

class StateSet {
public:
    explicit StateSet(StateIndex universe = 0) : universe_(universe) {}

    // Each state at most once (the search inserts every opened state once).
    void insert(StateIndex s) {
        ++size_;
        if (dense_) {
            bits_[s >> 6] |= std::uint64_t{1} << (s & 63);
            return;
        }
        list_.push_back(s);
        if (list_.size() > universe_ / 64 + 1024) densify();
    }
    void insert_all(std::span<const StateIndex> states) {
        for (StateIndex s : states) insert(s);
    }
    std::uint64_t size() const { return size_; }
    std::uint64_t memory_bytes() const { return 8 * (list_.capacity() + bits_.capacity()); }
    bool contains(StateIndex s) const {
        if (dense_) return (bits_[s >> 6] >> (s & 63)) & 1;
        return std::binary_search(list_.begin(), list_.end(), s);  // after finish()
    }
    // Sorts the list; call once inserting is done, before reading.
    void finish() { std::sort(list_.begin(), list_.end()); }

    // Calls f(s) for every state in ascending index order.
    template <class F>
    void for_each(F&& f) const {
        if (!dense_) {
            for (StateIndex s : list_) f(s);
            return;
        }
        for (std::size_t w = 0; w < bits_.size(); ++w)
            for (std::uint64_t word = bits_[w]; word; word &= word - 1)
                f(static_cast<StateIndex>(w * 64 + static_cast<unsigned>(__builtin_ctzll(word))));
    }
    std::vector<StateIndex> to_vector() const {
        std::vector<StateIndex> v;
        v.reserve(size_);
        for_each([&](StateIndex s) { v.push_back(s); });
        return v;
    }
    // Its parts, for saving (a checkpoint) and restoring: the list or the bit words.
    StateIndex universe() const { return universe_; }
    bool dense() const { return dense_; }
    const std::vector<std::uint64_t>& data() const { return dense_ ? bits_ : list_; }
    // Throws std::invalid_argument when the parts do not make a set over `universe`.
    static StateSet from_parts(StateIndex universe, bool dense, std::vector<std::uint64_t> data) {
        StateSet set(universe);
        if (dense) {
            if (data.size() != universe / 64 + 1 || data.back() >> (universe & 63))
                throw std::invalid_argument("a state bitset of the wrong size");
            for (std::uint64_t w : data) set.size_ += static_cast<std::uint64_t>(__builtin_popcountll(w));
            set.bits_ = std::move(data);
            set.dense_ = true;
        } else {
            for (StateIndex s : data)
                if (s >= universe) throw std::invalid_argument("a state outside the space");
            set.size_ = data.size();
            set.list_ = std::move(data);
        }
        return set;
    }
    bool operator==(const std::vector<StateIndex>& v) const { return to_vector() == v; }
    bool operator==(const StateSet& o) const { return to_vector() == o.to_vector(); }

private:
    void densify() {
        bits_.assign(universe_ / 64 + 1, 0);
        for (StateIndex s : list_) bits_[s >> 6] |= std::uint64_t{1} << (s & 63);
        list_.clear();
        list_.shrink_to_fit();
        dense_ = true;
    }
    StateIndex universe_;
    std::uint64_t size_ = 0;
    bool dense_ = false;
    std::vector<StateIndex> list_;
    std::vector<std::uint64_t> bits_;
};

}  // namespace rrcf
