#pragma once
// Which states exist, as the search asks it: one yes/no per state index. The
// spec layer builds one from constraints (validity.hpp); the core never knows how.
#include "rrcf/space.hpp"

namespace rrcf {

// Implementations are safe to call from many threads.
class StateFilter {
public:
    virtual ~StateFilter() = default;
    virtual bool valid(StateIndex s) const = 0;
};

}  // namespace rrcf
