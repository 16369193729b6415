#pragma once
// The files of `rrcf atlas --out DIR` (docs/atlas.md): NumPy arrays over the
// state index (action.npy, region.npy, rho.npy, nearest.npy, the smallest
// signed integer type that fits, -1 for an invalid state, rho -2 and nearest -1
// where no other action lies in the slice), regions.csv, and atlas.json
// (schema rrcf.atlas/1); with margins, margin.npy (float64, NaN where a state
// has none).
#include <atomic>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "rrcf/atlas.hpp"
#include "rrcf/output.hpp"
#include "rrcf/policy_file.hpp"
#include "rrcf/spec.hpp"

namespace rrcf {

// The decision margins (decision_margin.hpp) of states [first, first + n)
// that took `actions` (-1: invalid) into `out`, NaN where there is none; called
// in state order from the thread that asks the policy. Empty: no margin.npy.
using AtlasMargins =
    std::function<void(StateIndex first, std::span<const std::int16_t> actions, std::span<double> out)>;

// The margins of a policy that supplies scores, asked `batch` states at a time.
// Throws Error (--margins) at once where the policy has no scores (it asks
// state 0's), as the function does should it answer without them later.
AtlasMargins atlas_margins(Policy& policy, const Spec& spec, std::size_t batch);

struct AtlasInput {
    const Spec& spec;
    const PolicyFile& policy;
    std::vector<PolicySetting> settings;
    const Atlas& atlas;
    AtlasMargins margins = {};
};

// How many regions atlas.json lists as the most fragile and the most robust.
inline constexpr std::size_t kAtlasListed = 10;

// Writes DIR whole from an atlas kept in memory: every file into a sibling
// staging directory, then one rename (an existing DIR, with `overwrite`, is
// replaced only then). Throws OutputError (DIR exists without `overwrite`, a
// full disk, a permission); nothing is left at DIR on failure. False, and
// nothing put in place, where `interrupt` is set before the rename (it is
// checked between files).
bool write_atlas_dir(const std::string& dir, const AtlasInput& in, bool overwrite,
                     const std::atomic<bool>* interrupt = nullptr);

// What an atlas' files say of where it came from.
struct AtlasSource {
    const Spec& spec;
    const PolicyFile& policy;
    std::vector<PolicySetting> settings;
    AtlasMargins margins = {};
};
// Computes and writes DIR at once, as write_atlas_dir: compute(stream) is to
// run compute_atlas with `stream` as its AtlasOptions::stream, whose arrays go
// to DIR's staging directory as they come (the transform's scratch too, 16 or
// 20 bytes a state, removed when done). The same bytes as write_atlas_dir.
// Returns the atlas (regions and labels, min_rho filled). Interrupted (the
// atlas says so, or `interrupt` is set once it is computed, between its files
// or before the rename), it puts nothing in place and says so in the atlas it
// returns.
// Throws as write_atlas_dir, and what compute throws.
Atlas write_streamed_atlas_dir(const std::string& dir, const AtlasSource& source, bool overwrite,
                               const std::function<Atlas(AtlasStream&)>& compute,
                               const std::atomic<bool>* interrupt = nullptr);

// The check made before any work: throws as write_atlas_dir would for DIR itself.
void check_atlas_dir(const std::string& dir, bool overwrite);

}  // namespace rrcf
