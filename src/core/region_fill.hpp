#pragma once
// Exact mode as a flood fill over bitsets (private to src/core): the robustness
// region is the seed's connected component, so it can be found in index order,
// a word of 64 states at a time, instead of in metric order. See region_fill.cpp.
#include <atomic>
#include <cstddef>
#include <cstdint>

#include "rrcf/search.hpp"

namespace rrcf {

// Test hooks, for the unit tests alone: how many ties at its nearest distance
// one thread keeps before it drops them to find them again at the end (2^16),
// and how many fills have found their ties again, so that a test can lower the
// cap to reach that path on small spaces and show it was taken.
namespace fill_testing {
extern std::size_t ties_kept;
extern std::atomic<std::uint64_t> ties_found_again;
}  // namespace fill_testing

// Whether the fill can answer these options: exact mode without a distance or
// depth bound, count budgets, a time limit or a continuation, on a space whose
// bitsets (about 3 bits per state) fit a bitset index and half of max_memory.
// (fill_refusal in rrcf/search.hpp says why not.)
bool fill_applies(const Space& space, const SearchOptions& options);

// The same Explanation as the bucket queue's for these options: region, boundary,
// minimal counterfactuals, completeness and the visited/opened/policy_queries
// counts (each valid state met is asked once either way, but for more than
// 65,536 ties at the nearest distance one thread met, asked again at the end).
// An interrupt, or lists past max_memory, stop it with nothing certified. With
// jobs > 1 the policy must accept concurrent act() calls and must not run TBB
// work of its own (a nested fill task would wait for itself). Requires
// fill_applies(); policy errors propagate.
Explanation fill_region(const Space& space, Policy& policy, StateIndex seed, const SearchOptions& options);

}  // namespace rrcf
