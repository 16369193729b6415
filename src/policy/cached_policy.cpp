#include "rrcf/cached_policy.hpp"

#include "core/threads.hpp"
#include "policy/word_mask.hpp"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <memory>

#include <tbb/parallel_pipeline.h>
#include <tbb/task_arena.h>

namespace rrcf {

static_assert(kMaxActions - 1 <= INT16_MAX, "the dense cache holds every action index and its marks in 16 bits");

CachedPolicy::CachedPolicy(std::unique_ptr<Policy> inner, StateIndex space_size)
    : inner_(std::move(inner)), size_(space_size), dense_(space_size <= (StateIndex{1} << 28)) {
    if (dense_) dense_answers_.assign(space_size, -1);
}

inline bool CachedPolicy::lookup(StateIndex s, ActionId& a) const {
    if (dense_) [[likely]] {
        a = dense_answers_[s];
        return a >= 0;
    }
    return lookup_hashed(s, a);
}

bool CachedPolicy::lookup_hashed(StateIndex s, ActionId& a) const {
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

bool CachedPolicy::in_flight(StateIndex s) const {
    return dense_ ? dense_answers_[s] == kAsking : asking_.count(s) > 0;
}

void CachedPolicy::set_in_flight(StateIndex s, bool asking) {
    if (dense_) {
        if (asking || dense_answers_[s] == kAsking) dense_answers_[s] = asking ? kAsking : -1;
    } else if (asking) {
        asking_.insert(s);
    } else {
        asking_.erase(s);
    }
}

// Marks `mine` in flight, asks it with the lock released, stores the answers
// and wakes the calls waiting for them. Whatever happens (the policy fails,
// memory runs out), no state stays marked and the waiters are woken.
void CachedPolicy::ask(std::unique_lock<std::mutex>& lock, const std::vector<StateIndex>& mine) {
    std::vector<ActionId> answers(mine.size());
    struct Unmark {  // unmarking cannot throw: an assignment, or an erase
        CachedPolicy& cache;
        const std::vector<StateIndex>& states;
        bool stored = false;  // every state answered: the stores unmarked them
        ~Unmark() {
            if (!stored)
                for (StateIndex s : states) cache.set_in_flight(s, false);
            cache.answered_.notify_all();
        }
    } unmark{*this, mine};
    for (StateIndex s : mine) set_in_flight(s, true);
    lock.unlock();
    std::exception_ptr failure;
    try {
        std::unique_lock<std::mutex> one_at_a_time(inner_mutex_, std::defer_lock);
        if (!inner_->answers_concurrently()) one_at_a_time.lock();
        inner_->act(mine, answers);
    } catch (...) {
        failure = std::current_exception();
    }
    lock.lock();
    if (failure) std::rethrow_exception(failure);
    for (std::size_t i = 0; i < mine.size(); ++i) {
        if (!dense_) asking_.erase(mine[i]);
        store(mine[i], answers[i]);  // dense: over the in-flight mark
    }
    inner_queries_ += mine.size();
    unmark.stored = true;
}

bool CachedPolicy::action_word(std::uint64_t word, ActionId action, std::uint64_t& mask) {
    if (!dense_ || !full_.load(std::memory_order_acquire) || word >= (size_ + 63) / 64) return false;
    const std::size_t n = static_cast<std::size_t>(std::min<StateIndex>(64, size_ - word * 64));
    mask = equal_mask(dense_answers_.data() + word * 64, n, action);  // an invalid state's -1 never equals
    return true;
}

// Each state is asked once per process: a state another call is asking is
// waited for, not asked again (and asked here if that call failed).
void CachedPolicy::act(std::span<const StateIndex> states, std::span<ActionId> actions) {
    if (full_.load(std::memory_order_acquire)) {
        for (std::size_t i = 0; i < states.size(); ++i) lookup(states[i], actions[i]);
        return;
    }
    std::unique_lock<std::mutex> lock(mutex_);
    std::vector<StateIndex> open, mine, others;
    for (std::size_t i = 0; i < states.size(); ++i)
        if (!lookup(states[i], actions[i])) open.push_back(states[i]);
    if (!std::is_sorted(open.begin(), open.end()))  // most calls ask in index order already
        std::sort(open.begin(), open.end());       // a state may repeat within one call; ask it once
    open.erase(std::unique(open.begin(), open.end()), open.end());
    while (!open.empty()) {
        mine.clear();
        others.clear();
        for (StateIndex s : open) (in_flight(s) ? others : mine).push_back(s);
        if (!mine.empty()) ask(lock, mine);
        answered_.wait(lock, [&] {
            return std::none_of(others.begin(), others.end(), [&](StateIndex s) { return in_flight(s); });
        });
        open.clear();
        ActionId a;
        for (StateIndex s : others)
            if (!lookup(s, a)) open.push_back(s);
    }
    for (std::size_t i = 0; i < states.size(); ++i) lookup(states[i], actions[i]);
}

// A pipeline: batches are formed in index order (serial), asked (in parallel
// where the inner policy allows), and stored in order (serial), so a failure is
// rethrown for the first failing batch, as a plain loop would.
void CachedPolicy::fill_all(std::size_t batch, const StateFilter* validity,
                            const std::function<void(std::uint64_t, std::uint64_t)>& progress, unsigned jobs) {
    const auto started = std::chrono::steady_clock::now();
    batch = std::max<std::size_t>(batch, 1);
    jobs = inner_->answers_concurrently() ? static_cast<unsigned>(arena_threads(jobs)) : 1u;
    struct Batch {
        std::vector<StateIndex> states;
        std::vector<ActionId> actions;
        StateIndex next = 0;  // the first index after the batch
        std::exception_ptr failure;
    };
    StateIndex next = 0;
    const auto form = [&]() -> std::shared_ptr<Batch> {  // nullptr after the last
        if (next >= size_) return nullptr;
        auto b = std::make_shared<Batch>();
        std::lock_guard<std::mutex> lock(mutex_);  // against the storing stage
        ActionId known;
        for (; next < size_ && b->states.size() < batch; ++next)
            if ((!validity || validity->valid(next)) && !lookup(next, known)) b->states.push_back(next);
        b->next = next;
        return b;
    };
    const auto ask = [&](std::shared_ptr<Batch> b) {
        try {
            b->actions.assign(b->states.size(), 0);
            if (!b->states.empty()) inner_->act(b->states, b->actions);
        } catch (...) {
            b->failure = std::current_exception();
        }
        return b;
    };
    const auto store_all = [&](std::shared_ptr<Batch> b) {
        if (b->failure) std::rethrow_exception(b->failure);
        {
            std::lock_guard<std::mutex> lock(mutex_);
            for (std::size_t i = 0; i < b->states.size(); ++i) store(b->states[i], b->actions[i]);
            inner_queries_ += b->states.size();
        }
        if (progress) progress(b->next, size_);
    };
    if (jobs == 1) {  // no threads to start: a small table takes less time than an arena
        while (auto b = form()) store_all(ask(b));
    } else {
        const auto form_or_stop = [&](tbb::flow_control& fc) {
            auto b = form();
            if (!b) fc.stop();
            return b;
        };
        using Step = std::shared_ptr<Batch>;
        tbb::task_arena arena(static_cast<int>(jobs));
        arena.execute([&] {
            tbb::parallel_pipeline(2 * jobs,
                                   tbb::make_filter<void, Step>(tbb::filter_mode::serial_in_order, form_or_stop) &
                                       tbb::make_filter<Step, Step>(tbb::filter_mode::parallel, ask) &
                                       tbb::make_filter<Step, void>(tbb::filter_mode::serial_in_order, store_all));
        });
    }
    full_.store(true, std::memory_order_release);
    fill_seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
}

}  // namespace rrcf
