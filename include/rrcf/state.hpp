#pragma once
// States written as text: "0,1,2,1" (values in factor order) or
// "x=0,y=1,P=Y,D=G" (every factor named once). For a categorical or cyclic
// factor a token equal to a label is that label, otherwise an integer is the
// value's position; a numeric factor takes its integer value.
#include <span>
#include <string>
#include <string_view>
#include <utility>

#include "rrcf/space.hpp"

namespace rrcf {

// Throws rrcf::Error naming `source` (e.g. "--state" or "seeds.txt") and `line`.
StateIndex parse_state(const Space& space, std::string_view text, const std::string& source, int line = 0);
// The same from values already split (a JSON seed's list, CSV cells), so that
// a label may hold a comma or an '=': in factor order, or each factor named once.
StateIndex state_from_values(const Space& space, std::span<const std::string_view> values, const std::string& source,
                             int line = 0);
StateIndex state_from_named(const Space& space, std::span<const std::pair<std::string_view, std::string_view>> named,
                            const std::string& source, int line = 0);
std::uint64_t parse_value(const Factor& factor, std::string_view token, const std::string& source, int line = 0);

}  // namespace rrcf
