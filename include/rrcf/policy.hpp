#pragma once
// The policy as a black box: rrcf only asks it for actions, many states at a time.
#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "rrcf/space.hpp"

namespace rrcf {

// The action written for a state that the spec rules out (it is never asked).
inline constexpr ActionId kInvalidState = -1;

// What answering cost, for reports and logs.
struct PolicyCounters {
    std::optional<std::uint64_t> evaluations;  // states the model itself answered (networks); nullopt for tables
    double materialize_s = 0;                  // time spent computing a whole table up front
};

class Policy {
public:
    virtual ~Policy() = default;
    // actions[i] = pi(states[i]) for every i. Throws rrcf::Error naming the state
    // when the policy cannot answer (a state missing from a table, an action
    // outside the declared ones).
    virtual void act(std::span<const StateIndex> states, std::span<ActionId> actions) = 0;
    virtual PolicyCounters counters() const { return {}; }
};

}  // namespace rrcf
