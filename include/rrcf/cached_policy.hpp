#pragma once
// A memo in front of an expensive policy (a network): every state costs one
// query of the inner policy per process, and misses go to it in one batch.
// Thread-safe: concurrent searches share it (no lock once it is full). Calls
// reach the inner policy at once where it answers concurrently, one at a time
// otherwise; a state one call is asking, another waits for.
#include <atomic>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <unordered_map>
#include <unordered_set>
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
    // `progress` (when set) is told the states done of the total after each
    // batch, in order, one call at a time. With `jobs` > 1 and an inner policy
    // that answers concurrently, that many batches are asked at once; the
    // batches, the answers and a failure (the first failing batch's) are the
    // same as with one. Call it before any concurrent act().
    void fill_all(std::size_t batch, const StateFilter* validity = nullptr,
                  const std::function<void(std::uint64_t done, std::uint64_t total)>& progress = {}, unsigned jobs = 1);
    std::uint64_t inner_queries() const;
    PolicyCounters counters() const override { return {inner_queries(), fill_seconds_}; }
    bool answers_from_memory() const override { return full_.load() || inner_->answers_from_memory(); }
    bool answers_concurrently() const override { return answers_from_memory() || inner_->answers_concurrently(); }
    std::vector<PolicySetting> settings() const override { return inner_->settings(); }
    // Once materialized (every state answered), from the dense answers.
    bool action_word(std::uint64_t word, ActionId action, std::uint64_t& mask) override;
    // Not memoized: asked for a seed or two, not for the search.
    bool scores(std::span<const StateIndex> states, std::span<float> out) override {
        return inner_->scores(states, out);
    }
    std::optional<ActionId> box_action(const Box& box, double margin) override {
        return inner_->box_action(box, margin);
    }
    std::optional<std::string> box_refusal() const override { return inner_->box_refusal(); }

private:
    static constexpr std::int16_t kAsking = -2;  // in dense_answers_: a call is asking the state now
    bool lookup(StateIndex s, ActionId& a) const;
    bool lookup_hashed(StateIndex s, ActionId& a) const;
    void store(StateIndex s, ActionId a);
    bool in_flight(StateIndex s) const;
    void set_in_flight(StateIndex s, bool asking);
    void ask(std::unique_lock<std::mutex>& lock, const std::vector<StateIndex>& mine);

    std::unique_ptr<Policy> inner_;
    StateIndex size_;
    bool dense_;
    std::vector<std::int16_t> dense_answers_;  // -1 = not asked yet
    std::unordered_map<StateIndex, ActionId> hashed_answers_;
    std::unordered_set<StateIndex> asking_;  // hashed: the states calls are asking now
    std::uint64_t inner_queries_ = 0;
    double fill_seconds_ = 0;
    mutable std::mutex mutex_;          // the answers, the states in flight, the count
    std::mutex inner_mutex_;            // one inner call at a time, unless it answers concurrently
    std::condition_variable answered_;  // states left flight
    std::atomic<bool> full_{false};     // every state answered: lookups need no lock
};

}  // namespace rrcf
