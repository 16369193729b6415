#pragma once
// States written as text: "0,1,2,1" (values in factor order) or
// "x=0,y=1,P=Y,D=G" (every factor named once). For a categorical or cyclic
// factor a token equal to a label is that label, otherwise an integer is the
// value's position; a numeric factor takes its integer value.
#include <string>
#include <string_view>

#include "rrcf/space.hpp"

namespace rrcf {

// Throws rrcf::Error naming `source` (e.g. "--state" or "seeds.txt") and `line`.
StateIndex parse_state(const Space& space, std::string_view text, const std::string& source, int line = 0);
std::uint64_t parse_value(const Factor& factor, std::string_view token, const std::string& source, int line = 0);

}  // namespace rrcf
