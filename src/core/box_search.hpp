#pragma once
// Exact mode over certified boxes (private to src/core): the space split, only
// as far as the region's reach needs, into boxes the policy proves one action
// for (Policy::box_action) and small boxes asked state by state. The region is
// the seed's component of a0 boxes; its boundary, rho and minimal
// counterfactuals are counted over the boxes beside it. See box_search.cpp.
#include <cstdint>
#include <optional>
#include <string>

#include "rrcf/search.hpp"

namespace rrcf {

// Test hook, for the unit tests alone: the most states (repeats included) the
// boundary's pieces may hold to be counted by sorting them; past it they are
// counted as a union of boxes. A test sets 0 to take that path on small spaces.
namespace box_testing {
extern std::uint64_t boundary_states_sorted;
}  // namespace box_testing

// Whether the bounds engine can answer these options, apart from the policy:
// exact mode on every state (no constraints), no distance or depth bound, no
// continuation. nullopt when it can, else the option at fault.
std::optional<std::string> bounds_options_refusal(const SearchOptions& options);

// The same region, boundary, rho, minimal counterfactuals and completeness as
// the bucket queue's. On a region of more than kRegionStatesKept states the
// region is given as boxes (Explanation::boxes) and `region` stays empty.
// Budgets (max_expanded: boxes opened; max_policy_queries: states asked), the
// clock, max_memory and an interrupt stop it with nothing certified. Requires
// !bounds_options_refusal(options) and !policy.box_refusal(). With `trial`
// (auto's choice) it gives up, nullopt, once the boxes prove too few states
// for what their bounds cost (a network whose decisions change everywhere):
// the queue then answers, having lost at most a few thousand bounds.
std::optional<Explanation> bounds_region(const Space& space, Policy& policy, StateIndex seed,
                                         const SearchOptions& options, bool trial);

}  // namespace rrcf
