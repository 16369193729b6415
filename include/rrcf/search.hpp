#pragma once
// The search: robustness region and minimal counterfactuals of one decision.
// Knows only the space, the policy (as a black box) and the seed.
#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "rrcf/policy.hpp"
#include "rrcf/space.hpp"
#include "rrcf/state_filter.hpp"
#include "rrcf/state_set.hpp"

namespace rrcf {

enum class Mode {
    exact,   // the thesis' Algorithm 1: full region and all boundary counterfactuals
    cutoff,  // Algorithm 2: stop once every state at distance <= rho is settled
    radius,  // never leave the ball d(s0, s) <= max_distance
};
inline constexpr Named<Mode> kModeNames[] = {
    {Mode::exact, "exact"}, {Mode::cutoff, "cutoff"}, {Mode::radius, "radius"}};
constexpr NameTable<Mode> names_of(Mode) { return {"mode", kModeNames}; }

// How the minimal counterfactuals are sought. region: the thesis' way, among the
// region's boundary. ball: by a walk in order of metric distance over the whole
// space, through invalid states, so they are the metric minimum over valid states.
enum class CfSearch { region, ball };
inline constexpr Named<CfSearch> kCfSearchNames[] = {{CfSearch::region, "region"}, {CfSearch::ball, "ball"}};
constexpr NameTable<CfSearch> names_of(CfSearch) { return {"value", kCfSearchNames}; }

// Why a search ended before answering everything: a budget, a bound, the clock,
// memory or a signal. Reports and checkpoints write the names.
enum class StopReason { max_expanded, max_policy_queries, max_depth, max_distance, time, memory, interrupted };
inline constexpr Named<StopReason> kStopReasonNames[] = {{StopReason::max_expanded, "max_expanded"},
                                                         {StopReason::max_policy_queries, "max_policy_queries"},
                                                         {StopReason::max_depth, "max_depth"},
                                                         {StopReason::max_distance, "max_distance"},
                                                         {StopReason::time, "time"},
                                                         {StopReason::memory, "memory"},
                                                         {StopReason::interrupted, "interrupted"}};
constexpr NameTable<StopReason> names_of(StopReason) { return {"stop reason", kStopReasonNames}; }

// How exact mode finds the region. queue: layer by layer in metric order (Dial's
// bucket queue), the only engine for cutoff, radius, distance and depth bounds,
// constraints with budgets, and checkpoints. fill: a flood fill over bitsets, a word of 64 states at a time,
// in index order; the same explanation and counts, faster on large spaces.
// bounds: over boxes of states the policy proves one action for at once (a
// dense network's output bounds), split down to single states near a decision
// boundary; the same explanation, on spaces far too large to ask state by state.
// automatic: fill where it applies and the policy answers from memory; bounds
// where it applies on a space of more than kBoundsAutoStates states; else queue.
enum class Engine { automatic, queue, fill, bounds };
inline constexpr Named<Engine> kEngineNames[] = {
    {Engine::automatic, "auto"}, {Engine::queue, "queue"}, {Engine::fill, "fill"}, {Engine::bounds, "bounds"}};
constexpr NameTable<Engine> names_of(Engine) { return {"engine", kEngineNames}; }
// Where auto takes the bounds engine: spaces past what a network is
// materialized for by default (--materialize-threshold).
inline constexpr StateIndex kBoundsAutoStates = 1'000'000;
// The bounds engine keeps a region of at most this many states as states
// (Explanation::region); a larger one as its boxes (Explanation::boxes).
inline constexpr std::uint64_t kRegionStatesKept = std::uint64_t{1} << 24;

struct SearchProgress {
    std::uint64_t opened = 0, visited = 0;  // so far
    Distance distance = 0;                  // the distance being opened (queue engine)
    bool by_distance = true;                // false for the fill, which has no distance order
};

struct SearchOptions {
    Mode mode = Mode::exact;
    std::optional<Distance> max_distance;       // required by radius; a bound in any mode
    std::optional<std::uint64_t> max_expanded;  // states dequeued and expanded ("opened")
    std::optional<std::uint64_t> max_policy_queries;
    std::optional<std::uint64_t> max_depth;        // search hops from the seed (spaces up to 2^40 states)
    std::size_t batch_size = 4096;                 // states handed to the policy at once
    unsigned jobs = 1;                             // threads expanding a layer (results do not depend on it)
    std::optional<std::uint64_t> boundary_limit;   // keep at most this many boundary counterfactuals as a list
    std::optional<double> time_limit_s;            // stop ("time") once the search has run this long
    std::optional<std::uint64_t> max_memory;       // stop ("memory") before its own structures pass this many bytes
    const std::atomic<bool>* interrupt = nullptr;  // stop ("interrupted") once it is set (a signal handler's flag)
    bool keep_continuation = false;  // on a budget, time, memory or interrupt stop, fill Explanation::continuation
    const StateFilter* validity = nullptr;  // which states exist (nullptr: all); never asked, counted or reported
    CfSearch cf_search = CfSearch::region;
    Engine engine = Engine::automatic;
    std::vector<ActionId> targets;  // "why not a'?": the nearest valid states choosing each
    // Told how far the search is between chunks of work (from the thread that
    // called explain()); for a progress display, so it must be cheap.
    std::function<void(const SearchProgress&)> progress;
};

struct Counterfactual {
    StateIndex state = 0;
    ActionId action = 0;
    Distance distance = 0;  // metric distance d(s0, state), never the search depth
};

enum class CounterfactualStatus { found, proven_absent, unknown };
inline constexpr Named<CounterfactualStatus> kCounterfactualStatusNames[] = {
    {CounterfactualStatus::found, "found"},
    {CounterfactualStatus::proven_absent, "proven_absent"},
    {CounterfactualStatus::unknown, "unknown"}};
constexpr NameTable<CounterfactualStatus> names_of(CounterfactualStatus) {
    return {"status", kCounterfactualStatusNames};
}

// found: the nearest distance and every state at it (certified). proven_absent:
// no valid state chooses it. not_found: none met within the bounds and budgets.
// unknown: some met, but a budget stopped the walk before certifying them.
enum class TargetStatus { found, proven_absent, not_found, unknown };
inline constexpr Named<TargetStatus> kTargetStatusNames[] = {{TargetStatus::found, "found"},
                                                             {TargetStatus::proven_absent, "proven_absent"},
                                                             {TargetStatus::not_found, "not_found"},
                                                             {TargetStatus::unknown, "unknown"}};
constexpr NameTable<TargetStatus> names_of(TargetStatus) { return {"target status", kTargetStatusNames}; }

struct TargetResult {
    ActionId action = 0;
    TargetStatus status = TargetStatus::not_found;
    std::optional<Distance> distance;    // set when found
    std::vector<Counterfactual> states;  // the nearest met, by index
};

// The metric walk's own counts (cf_search ball or targets).
struct WalkStats {
    std::uint64_t opened = 0;          // states dequeued, invalid ones included
    std::uint64_t policy_queries = 0;  // valid states asked
    std::uint64_t invalid = 0;         // invalid states passed through
    double elapsed_s = 0;
    std::optional<StopReason> stopped;
};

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
    std::uint64_t boxes_bounded = 0;   // bounds engine: boxes whose action the policy was asked to prove
    std::uint64_t boxes_certified = 0;  // of which proved
};

// What the queue search has established towards its claims, as one piece: held
// by the search, copied into a Continuation by a stop, assigned back by
// resume(), written and read field by field by the checkpoint codec (its one
// table, kClaimFields in src/batch/checkpoint.cpp). A field added here is one
// row there.
struct SearchClaims {
    std::optional<Distance> nearest;          // the nearest counterfactual met
    Distance cut_below = ~Distance{0};        // the smallest distance a bound cut off (none: the largest)
    bool truncated = false;                   // a bound (not a budget) cut something off
    std::optional<StopReason> cut_stop;       // the first bound that cut: max_depth or max_distance
    std::optional<Distance> nearest_invalid;  // the nearest invalid state met
    bool operator==(const SearchClaims&) const = default;
};

// Where a stopped search stands, so that resume() can go on from there: the
// visited set, the queue, the part of a layer not yet opened, and the answers
// and counts so far. Only the count budgets, time, memory and interrupts may
// differ on resuming; the mode, seed, max_distance and max_depth shape the
// frontier and must be those of the first run.
struct Continuation {
    Mode mode = Mode::exact;
    StateIndex seed = 0;
    ActionId seed_action = 0;
    std::optional<Distance> max_distance;
    std::optional<std::uint64_t> max_depth;
    bool visited_dense = false;
    std::vector<std::uint64_t> visited;  // bit words over the index, or the states
    Distance current = 0;                // the distance being opened
    struct Bucket {
        Distance distance = 0;
        std::vector<std::uint64_t> entries;  // queue entries (state, hop count, flags)
    };
    std::vector<Bucket> queue;
    std::vector<std::uint64_t> unfinished;       // rest of the layer at `current` being opened
    std::optional<Distance> unfinished_nearest;  // the nearest distance that layer was opened with
    StateSet region;
    std::vector<Counterfactual> boundary, minimal;
    bool boundary_listed = true;
    std::uint64_t boundary_size = 0;
    SearchClaims claims;
    SearchStats stats;
};

struct BoxedRegion {
    std::vector<Box> boxes;  // by their lowest state
    std::uint64_t size = 0;  // states in all
};

struct Explanation {
    Mode mode = Mode::exact;
    StateIndex seed = 0;
    ActionId seed_action = 0;
    StateSet region;                       // every region state opened (ascending on reading)
    std::vector<Counterfactual> boundary;  // every counterfactual met, by (distance, index), if listed
    bool boundary_listed = true;           // false when boundary_limit dropped the list
    std::uint64_t boundary_size = 0;       // counterfactuals met
    std::vector<Counterfactual> minimal;   // the nearest ones, by index
    CounterfactualStatus status = CounterfactualStatus::unknown;
    std::optional<Distance> rho;  // set only when proven
    Completeness complete;
    std::optional<StopReason> stopped;  // the limit that stopped the region search, else the metric walk
    CfSearch cf_search = CfSearch::region;
    // Proven: no valid state nearer than rho chooses another action, and every
    // one at rho is listed (for region, when no invalid state lies nearer than rho).
    bool metric_minimal = false;
    std::optional<Distance> nearest_invalid;  // the nearest invalid state the region search met
    std::vector<TargetResult> targets;        // one per SearchOptions::targets, in order
    SearchStats stats;
    std::optional<WalkStats> walk;
    std::optional<Continuation> continuation;  // when stopped early and options.keep_continuation
    // The bounds engine, on a region of more than kRegionStatesKept states: the
    // region as disjoint boxes, `region` then empty.
    std::optional<BoxedRegion> boxes;
    std::uint64_t region_size() const { return boxes ? boxes->size : region.size(); }
};

// Throws std::invalid_argument for inconsistent options (radius without a
// max_distance, a seed outside the space, max_depth on a space of more than
// 2^40 states, Engine::fill where it does not apply); policy errors propagate.
// With jobs > 1, act() is called from several threads at once only when the
// policy answers_concurrently(); otherwise the search runs on one thread.
Explanation explain(const Space& space, Policy& policy, StateIndex seed, const SearchOptions& options);

// Why these options cannot be searched at all, or nullopt: the option at fault,
// as SearchOptions names it ("mode", "max_expanded", "max_policy_queries",
// "max_depth"), and why. The command line names its flag from `option`.
// explain() and resume() throw std::invalid_argument with `why`. Never throws.
struct OptionsRefusal {
    std::string option, why;
};
std::optional<OptionsRefusal> options_refusal(const Space& space, const SearchOptions& options);

// Why Engine::fill cannot answer these options ("a count budget", "a time
// limit", ...), or nullopt when it can. Never throws.
std::optional<std::string> fill_refusal(const Space& space, const SearchOptions& options);

// The region's states: `region`, or the states of its boxes (a bitset over the
// space; throws std::invalid_argument past 2^40 states).
StateSet region_states(const Space& space, const Explanation& ex);

// Why Engine::bounds cannot answer these options with this policy (another
// mode, constraints, a distance bound; a policy that cannot bound a box: its
// Policy::box_refusal()), or nullopt when it can. Never throws.
std::optional<std::string> bounds_refusal(const Policy& policy, const SearchOptions& options);

// Goes on from a stopped search with new budgets. When it ends without another
// stop, its explanation is exactly that of one uninterrupted explain() (stats
// are cumulative). Throws std::invalid_argument when the continuation does not
// fit the space and options (another mode, bound or space; a damaged state).
Explanation resume(const Space& space, Policy& policy, const Continuation& from, const SearchOptions& options);

}  // namespace rrcf
