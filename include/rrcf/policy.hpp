#pragma once
// The policy as a black box: rrcf only asks it for actions, many states at a time.
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "rrcf/box.hpp"
#include "rrcf/names.hpp"
#include "rrcf/space.hpp"

namespace rrcf {

// The action written for a state that the spec rules out (it is never asked).
inline constexpr ActionId kInvalidState = -1;

// What answering cost, for reports and logs.
struct PolicyCounters {
    std::optional<std::uint64_t> evaluations;  // states the model itself answered (networks); nullopt for tables
    double materialize_s = 0;                  // time spent computing a whole table up front
};

// One effective setting of a policy (a network's observation key, a program's
// command): its value as text and where it came from (spec, side-car, flag,
// default, file, program), for `rrcf check` and the report's policy block.
enum class SettingSource { spec, sidecar, flag, file, program, defaulted };
inline constexpr Named<SettingSource> kSettingSourceNames[] = {
    {SettingSource::spec, "spec"}, {SettingSource::sidecar, "side-car"}, {SettingSource::flag, "flag"},
    {SettingSource::file, "file"}, {SettingSource::program, "program"},  {SettingSource::defaulted, "default"}};
constexpr NameTable<SettingSource> names_of(SettingSource) { return {"setting source", kSettingSourceNames}; }

struct PolicySetting {
    std::string key, value;
    SettingSource source = SettingSource::defaulted;
};

class Policy {
public:
    virtual ~Policy() = default;
    // actions[i] = pi(states[i]) for every i. Throws rrcf::Error naming the state
    // when the policy cannot answer (a state missing from a table, an action
    // outside the declared ones).
    virtual void act(std::span<const StateIndex> states, std::span<ActionId> actions) = 0;
    virtual PolicyCounters counters() const { return {}; }
    // True when every answer is a memory read (a table, a materialized cache), so
    // asking a few states at a time costs no more than asking thousands.
    virtual bool answers_from_memory() const { return false; }
    // True when act() may run on several threads at once, each call as fast as
    // alone: every policy answering from memory, and a network with a runtime
    // instance per call; false: one call at a time (a program).
    virtual bool answers_concurrently() const { return answers_from_memory(); }
    virtual std::vector<PolicySetting> settings() const { return {}; }
    // Every action's score for each state, the numbers the action is the argmax
    // of (a network's logits or Q-values): scores[i * actions + a]. False, the
    // span untouched, for a policy without them (tables, programs, a network
    // whose output is the action). Throws as act().
    virtual bool scores(std::span<const StateIndex> states, std::span<float> scores) {
        (void)states, (void)scores;
        return false;
    }
    // The states word * 64 .. word * 64 + 63 that choose `action`, as bits (bit i:
    // state word * 64 + i; none past the space's end), when the policy can tell
    // without a call per state (a dense table in memory: one compare of 64
    // entries). False, `mask` untouched, otherwise. A bit it sets is a state act()
    // answers `action` for; a state it leaves clear must still be asked.
    virtual bool action_word(std::uint64_t word, ActionId action, std::uint64_t& mask) {
        (void)word, (void)action, (void)mask;
        return false;
    }
    // The action every state of `box` is answered, when the policy proves it
    // without asking each state (a dense network's output bounds), winning by
    // more than `margin` over every other score; nullopt when it cannot. The
    // bounds engine believes it: a box it names answers that action, always.
    virtual std::optional<ActionId> box_action(const Box& box, double margin) {
        (void)box, (void)margin;
        return std::nullopt;
    }
    // Why box_action() never proves anything here, or nullopt when it may.
    virtual std::optional<std::string> box_refusal() const { return std::string("a policy that answers state by state (a table or a program)"); }
};

// A policy in front of another that forwards every question it does not
// change, so that a question added to Policy reaches the inner policy through
// every wrapper (a wrapper that forgot scores() hid a network's margin).
class ForwardingPolicy : public Policy {
public:
    explicit ForwardingPolicy(std::unique_ptr<Policy> inner) : inner_(std::move(inner)) {}
    void act(std::span<const StateIndex> states, std::span<ActionId> actions) override { inner_->act(states, actions); }
    PolicyCounters counters() const override { return inner_->counters(); }
    bool answers_from_memory() const override { return inner_->answers_from_memory(); }
    bool answers_concurrently() const override { return inner_->answers_concurrently(); }
    std::vector<PolicySetting> settings() const override { return inner_->settings(); }
    bool scores(std::span<const StateIndex> states, std::span<float> out) override {
        return inner_->scores(states, out);
    }
    // A wrapper whose act() changes or counts the answers overrides this too.
    bool action_word(std::uint64_t word, ActionId action, std::uint64_t& mask) override {
        return inner_->action_word(word, action, mask);
    }
    std::optional<ActionId> box_action(const Box& box, double margin) override {
        return inner_->box_action(box, margin);
    }
    std::optional<std::string> box_refusal() const override { return inner_->box_refusal(); }

protected:
    Policy& inner() const { return *inner_; }

private:
    std::unique_ptr<Policy> inner_;
};

}  // namespace rrcf
