#pragma once
// The policy as a black box: rrcf only asks it for actions, many states at a time.
#include <span>
#include <string>

#include "rrcf/space.hpp"

namespace rrcf {

class Policy {
public:
    virtual ~Policy() = default;
    // actions[i] = pi(states[i]) for every i. Throws rrcf::Error naming the state
    // when the policy cannot answer (a state missing from a table, an action
    // outside the declared ones).
    virtual void act(std::span<const StateIndex> states, std::span<ActionId> actions) = 0;
};

}  // namespace rrcf
