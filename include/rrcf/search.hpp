#pragma once
// The search: robustness region and minimal counterfactuals of one decision.
// Knows only the space, the policy (as a black box) and the seed.
#include <atomic>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "rrcf/policy.hpp"
#include "rrcf/space.hpp"
#include "rrcf/state_set.hpp"

namespace rrcf {

enum class Mode {
    exact,   // the thesis' Algorithm 1: full region and all boundary counterfactuals
    cutoff,  // Algorithm 2: stop once every state at distance <= rho is settled
    radius,  // never leave the ball d(s0, s) <= max_distance
};
const char* to_string(Mode mode);

struct SearchOptions {
    Mode mode = Mode::exact;
    std::optional<Distance> max_distance;         // required by radius; a bound in any mode
    std::optional<std::uint64_t> max_expanded;     // states dequeued and expanded ("opened")
    std::optional<std::uint64_t> max_policy_queries;
    std::optional<std::uint64_t> max_depth;        // search hops from the seed (spaces up to 2^40 states)
    std::size_t batch_size = 4096;                 // states handed to the policy at once
    unsigned jobs = 1;                             // threads expanding a layer (results do not depend on it)
    std::optional<std::uint64_t> boundary_limit;   // keep at most this many boundary counterfactuals as a list
    std::optional<double> time_limit_s;            // stop ("time") once the search has run this long
    std::optional<std::uint64_t> max_memory;       // stop ("memory") before its own structures pass this many bytes
    const std::atomic<bool>* interrupt = nullptr;  // stop ("interrupted") once it is set (a signal handler's flag)
};

struct Counterfactual {
    StateIndex state = 0;
    ActionId action = 0;
    Distance distance = 0;  // metric distance d(s0, state), never the search depth
};

enum class CounterfactualStatus { found, proven_absent, unknown };
const char* to_string(CounterfactualStatus status);

// What the report may claim. region/boundary: the lists are the full robustness
// region R and all its boundary counterfactuals. radius: rho is proven to be the
// global minimum. tied_minima: every counterfactual at distance rho is listed.
struct Completeness {
    bool region = false;
    bool boundary = false;
    bool radius = false;
    bool tied_minima = false;
};

struct SearchStats {
    std::uint64_t visited = 0;         // states ever enqueued, seed included
    std::uint64_t opened = 0;          // states dequeued and asked for
    std::uint64_t policy_queries = 0;  // distinct states asked
    double elapsed_s = 0;              // the search, policy queries included
    double load_s = 0;                 // loading the policy before it (materializing a network included)
    double materialize_s = 0;          // of which computing a network's whole table
};

struct Explanation {
    Mode mode = Mode::exact;
    StateIndex seed = 0;
    ActionId seed_action = 0;
    StateSet region;                         // every region state opened (ascending on reading)
    std::vector<Counterfactual> boundary;    // every counterfactual met, by (distance, index), if listed
    bool boundary_listed = true;             // false when boundary_limit dropped the list
    std::uint64_t boundary_size = 0;         // counterfactuals met
    std::vector<Counterfactual> minimal;     // the nearest ones, by index
    CounterfactualStatus status = CounterfactualStatus::unknown;
    std::optional<Distance> rho;             // set only when proven
    Completeness complete;
    std::optional<std::string> stopped;      // the budget that stopped the search
    SearchStats stats;
};

// Throws std::invalid_argument for inconsistent options (radius without a
// max_distance, a seed outside the space, max_depth on a space of more than
// 2^40 states); policy errors propagate. With jobs > 1 the policy must accept
// concurrent act() calls (tables do; CachedPolicy serializes a network).
Explanation explain(const Space& space, Policy& policy, StateIndex seed, const SearchOptions& options);

}  // namespace rrcf
