#pragma once
// The walk in order of metric distance over the whole space (private to src/):
// --cf-search ball and --target.
#include "rrcf/policy.hpp"
#include "rrcf/search.hpp"

namespace rrcf {

// Runs when options ask for cf_search ball or targets, after the region search
// filled `ex` (seed action included): replaces the minimal counterfactuals (ball)
// and fills ex.targets and ex.walk. Nothing else of `ex` changes.
void walk_by_metric(const Space& space, Policy& policy, const SearchOptions& options, Explanation& ex);

}  // namespace rrcf
