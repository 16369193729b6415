#pragma once
// A memo in front of an expensive policy (a network): every state costs one
// query of the inner policy per process, and misses go to it in one batch.
// Thread-safe: concurrent searches share it (one lock; none once it is full).
#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <unordered_map>
#include <vector>

#include "rrcf/policy.hpp"
#include "rrcf/state_filter.hpp"

namespace rrcf {

class CachedPolicy final : public Policy {
public:
    CachedPolicy(std::unique_ptr<Policy> inner, StateIndex space_size);
    void act(std::span<const StateIndex> states, std::span<ActionId> actions) override;

    // Asks the inner policy for every valid state of the space, `batch` at a
    // time, so later searches run as on a table ("materialize"). Invalid states
    // are never asked; looking one up afterwards gives -1.
    // `progress` (when set) is told the states done of the total after each batch.
    void fill_all(std::size_t batch, const StateFilter* validity = nullptr,
                  const std::function<void(std::uint64_t done, std::uint64_t total)>& progress = {});
    double fill_seconds() const { return fill_seconds_; }  // time fill_all took
    std::uint64_t inner_queries() const;
    PolicyCounters counters() const override { return {inner_queries(), fill_seconds_}; }
    bool answers_from_memory() const override { return full_.load() || inner_->answers_from_memory(); }
    std::vector<PolicySetting> settings() const override { return inner_->settings(); }

private:
    bool lookup(StateIndex s, ActionId& a) const;
    void store(StateIndex s, ActionId a);

    std::unique_ptr<Policy> inner_;
    StateIndex size_;
    bool dense_;
    std::vector<std::int16_t> dense_answers_;  // -1 = not asked yet
    std::unordered_map<StateIndex, ActionId> hashed_answers_;
    std::uint64_t inner_queries_ = 0;
    double fill_seconds_ = 0;
    mutable std::mutex mutex_;
    std::atomic<bool> full_{false};  // every state answered: lookups need no lock
    std::vector<StateIndex> misses_;
    std::vector<ActionId> miss_actions_;
};

}  // namespace rrcf
