#pragma once
// What a region search may claim once it ends (private to src/core): shared by
// the bucket queue and the fill, so both engines state their results one way.
#include <optional>

#include "rrcf/search.hpp"

namespace rrcf {

struct SearchEnd {
    std::optional<Distance> nearest;          // the nearest counterfactual met
    Distance settled_below = 0;               // every state closer than this was opened
    bool cut_short = false;                   // a bound, a budget, a limit or a signal ended it early
    std::optional<Distance> nearest_invalid;  // the nearest invalid state met
};

// Sorts the lists, finishes the region and sets complete, rho, status,
// metric_minimal and nearest_invalid from how the search ended.
void certify(Explanation& ex, const SearchEnd& end);

}  // namespace rrcf
