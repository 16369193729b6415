#include "rrcf/cached_policy.hpp"

#include <algorithm>
#include <chrono>

namespace rrcf {

CachedPolicy::CachedPolicy(std::unique_ptr<Policy> inner, StateIndex space_size)
    : inner_(std::move(inner)), size_(space_size), dense_(space_size <= (StateIndex{1} << 28)) {
    if (dense_) dense_answers_.assign(space_size, -1);
}

bool CachedPolicy::lookup(StateIndex s, ActionId& a) const {
    if (dense_) {
        a = dense_answers_[s];
        return a >= 0;
    }
    const auto it = hashed_answers_.find(s);
    if (it == hashed_answers_.end()) return false;
    a = it->second;
    return true;
}

void CachedPolicy::store(StateIndex s, ActionId a) {
    if (dense_)
        dense_answers_[s] = static_cast<std::int16_t>(a);
    else
        hashed_answers_[s] = a;
}

std::uint64_t CachedPolicy::inner_queries() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return inner_queries_;
}

void CachedPolicy::act(std::span<const StateIndex> states, std::span<ActionId> actions) {
    if (full_.load(std::memory_order_acquire)) {
        for (std::size_t i = 0; i < states.size(); ++i) lookup(states[i], actions[i]);
        return;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    misses_.clear();
    for (std::size_t i = 0; i < states.size(); ++i)
        if (!lookup(states[i], actions[i])) misses_.push_back(states[i]);
    if (misses_.empty()) return;
    // A state may repeat within one call; ask it once.
    std::sort(misses_.begin(), misses_.end());
    misses_.erase(std::unique(misses_.begin(), misses_.end()), misses_.end());
    miss_actions_.assign(misses_.size(), 0);
    inner_->act(misses_, miss_actions_);
    inner_queries_ += misses_.size();
    for (std::size_t i = 0; i < misses_.size(); ++i) store(misses_[i], miss_actions_[i]);
    for (std::size_t i = 0; i < states.size(); ++i) lookup(states[i], actions[i]);
}

void CachedPolicy::fill_all(std::size_t batch, const StateFilter* validity,
                            const std::function<void(std::uint64_t, std::uint64_t)>& progress) {
    const auto started = std::chrono::steady_clock::now();
    batch = std::max<std::size_t>(batch, 1);
    std::vector<StateIndex> states;
    std::vector<ActionId> actions;
    for (StateIndex next = 0; next < size_;) {
        states.clear();
        for (; next < size_ && states.size() < batch; ++next)
            if (!validity || validity->valid(next)) states.push_back(next);
        actions.resize(states.size());
        act(states, actions);
        if (progress) progress(next, size_);
    }
    full_.store(true, std::memory_order_release);
    fill_seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
}

}  // namespace rrcf
