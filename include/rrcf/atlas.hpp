#pragma once
// The whole policy at once: for every valid state its action, its robustness
// region (a connected component of the graph whose edges join unit-perturbation
// neighbours with the same action; invalid states are no nodes), and rho, the
// distance to the nearest valid state with another action in its slice (the
// frozen factors held), with the lowest-indexed such state.
//
// rho is the metric distance, as explain's without constraints and as
// `explain --cf-search ball`'s with them: computed by a separable distance
// transform (one pass per factor, carrying the two nearest states of distinct
// actions), not by searching from each state.
//
// Memory, kept: the transform runs before the labelling and is handed back to
// the kernel as rho is read off it, so that at most 18 bytes a state are held
// at once (the actions and the transform's 16; 22 where the transform's
// distances pass 2^24 - 2 or an action above 254 is answered), and 14 at the
// end (the arrays below); besides, 40 bytes a region.
//
// Memory, streamed (AtlasOptions::stream, for `rrcf atlas --out`): the
// actions, rho and nearest go to the stream as they are computed, the
// transform works slab by slab (AtlasOptions::slab_bytes) through the
// stream's scratch, and the atlas holds only the actions (1 byte a state for
// at most 255 actions, else 2) and the regions' labels (4); besides, a slab or
// a block of columns a thread. Where the space does not split (see
// core/slab_plan.hpp), the transform holds its 16 or 20 bytes a state at once.
//
// Part of the search core: it knows only the space, a policy, a filter and a
// stream (an interface; the files behind it are the report layer's).
// compute_atlas is not thread-safe for one Atlas; the policy is asked from the
// calling thread only; with jobs > 1 the transform and the labelling run on a
// oneTBB arena of that many threads (at most the machine's).
#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <utility>
#include <vector>

#include "rrcf/policy.hpp"
#include "rrcf/space.hpp"
#include "rrcf/state_array.hpp"
#include "rrcf/state_filter.hpp"

namespace rrcf {

// Where a streamed atlas puts what it does not keep. Calls come from the
// threads of compute_atlas' arena, several at once where the comment says so.
class AtlasStream {
public:
    virtual ~AtlasStream() = default;
    // Every state's action (-1: invalid) in index order, from the calling thread.
    virtual void actions(StateIndex first, const std::int16_t* action, std::size_t count) = 0;
    // rho and nearest (Atlas::kNone where invalid or none) of states
    // [first, first + count): disjoint ranges, in any order, several at once.
    virtual void rho(StateIndex first, const std::uint32_t* rho, const std::uint32_t* nearest, std::size_t count) = 0;
    // The transform's cells between its two halves: every byte read was
    // written before; several at once, for disjoint bytes.
    virtual void write_scratch(std::uint64_t offset, const void* data, std::size_t bytes) = 0;
    virtual void read_scratch(std::uint64_t offset, void* data, std::size_t bytes) = 0;
    // The scratch is read no more (its space may go back), from the calling thread.
    virtual void drop_scratch() = 0;
};

struct AtlasOptions {
    const StateFilter* validity = nullptr;  // which states exist (nullptr: all)
    std::size_t batch_size = 1 << 16;       // states per policy call
    unsigned jobs = 1;                      // threads of the distance transform and the labelling
    const std::atomic<bool>* interrupt = nullptr;
    // Told each phase's work done of its total, in its unit: the states asked,
    // the transform's passes (or slabs and blocks of columns), the states
    // labelled. From any thread, so it must be thread-safe.
    std::function<void(const char* phase, std::uint64_t done, std::uint64_t total, const char* unit)> progress;
    // Streamed: the actions, rho and nearest go to `stream` and the Atlas
    // keeps none of them (its regions' min_rho left unset: the stream saw rho).
    AtlasStream* stream = nullptr;
    // The transform's cells a thread holds at once, in bytes; 0: all of them.
    // Otherwise the passes of the inner factors run slab by slab (a slab: one
    // value of the outer factors), then the outer ones a block of columns at a
    // time, through the stream's scratch (an in-memory one without a stream).
    // One slab where no split keeps a wide enough block of every slab within it (core/slab_plan.hpp).
    std::uint64_t slab_bytes = 0;
    // How many actions the policy may answer (the spec's); 0: up to 32768.
    std::size_t actions = 0;
};

struct AtlasRegion {
    StateIndex representative = 0;  // its lowest-indexed state
    ActionId action = 0;
    std::uint64_t size = 0;
    std::optional<Distance> min_rho;  // the smallest rho of its states; nullopt when none has one

    void offer_rho(std::uint32_t rho) {  // one of its states' rho (Atlas::kNone: none)
        if (rho != ~std::uint32_t{0} && (!min_rho || rho < *min_rho)) min_rho = rho;
    }
};

// Streamed, `action`, `rho` and `nearest` stay empty and the regions' min_rho unset.
struct Atlas {
    static constexpr std::uint32_t kNone = ~std::uint32_t{0};  // invalid state, or no counterfactual
    StateArray<std::int16_t> action;                           // per state; -1 for an invalid state
    StateArray<std::uint32_t> region;                          // per state: index into `regions`; kNone when invalid
    StateArray<std::uint32_t> rho;      // per state; kNone when invalid or no other action in its slice
    StateArray<std::uint32_t> nearest;  // per state: the lowest-indexed state at rho; kNone likewise
    std::vector<AtlasRegion> regions;   // ordered by representative
    std::uint64_t valid_states = 0;
    bool interrupted = false;                        // stopped by `interrupt`: the arrays are incomplete
    double ask_s = 0, transform_s = 0, label_s = 0;  // the phases' seconds, in that order
};

// The largest space an atlas holds (its arrays index states with 32 bits).
inline constexpr StateIndex kMaxAtlasStates = (StateIndex{1} << 32) - 1;
// The most bytes held at once while `atlases` atlases of `space` are computed
// one after another and kept, for policies answering at most `actions`
// distinct actions (the spec's); the regions' 40 bytes each are not counted
// (how many there are is known only at the end).
std::uint64_t atlas_memory_bytes(const Space& space, std::size_t actions, std::size_t atlases = 1);
// The same of one streamed atlas with `jobs` threads and `slab_bytes`; the
// scratch it writes, 16 or 20 bytes a state where there is more than one slab,
// is not counted.
std::uint64_t streamed_atlas_memory_bytes(const Space& space, std::size_t actions, std::uint64_t slab_bytes,
                                          unsigned jobs);

// How many valid states have each rho, ascending; `none`: those with no other
// action in their slice.
struct RhoHistogram {
    std::vector<std::pair<Distance, std::uint64_t>> counts;
    std::uint64_t none = 0;
};
// Counts rho values one at a time (a writer reading them back from a stream).
class RhoCounter {
public:
    void add(std::uint32_t rho);  // a valid state's (Atlas::kNone: none)
    RhoHistogram histogram() const;

private:
    std::vector<std::uint64_t> dense_;  // grows to the largest rho below 2^20 met
    std::map<std::uint32_t, std::uint64_t> sparse_;
    std::uint64_t none_ = 0;
};
RhoHistogram rho_histogram(const Atlas& atlas);

// Throws std::invalid_argument when the space has more than kMaxAtlasStates
// states, an action above 32767 (or past options.actions) is answered, or the transform's distances pass
// 2^32 - 2; whatever the policy or the stream throws.
Atlas compute_atlas(const Space& space, Policy& policy, const AtlasOptions& options);

}  // namespace rrcf
