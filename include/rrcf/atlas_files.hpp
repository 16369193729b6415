#pragma once
// The files of `rrcf atlas --out DIR` (docs/atlas.md): NumPy arrays over the
// state index (action.npy, region.npy, rho.npy, nearest.npy, the smallest
// signed integer type that fits, -1 for an invalid state, rho -2 and nearest -1
// where no other action lies in the slice), regions.csv, and atlas.json
// (schema rrcf.atlas/1).
#include <string>
#include <vector>

#include "rrcf/atlas.hpp"
#include "rrcf/output.hpp"
#include "rrcf/policy_file.hpp"
#include "rrcf/spec.hpp"

namespace rrcf {

struct AtlasInput {
    const Spec& spec;
    const PolicyFile& policy;
    std::vector<PolicySetting> settings;
    const Atlas& atlas;
};

// How many regions atlas.json lists as the most fragile and the most robust.
inline constexpr std::size_t kAtlasListed = 10;

// `rho`: rho_histogram(in.atlas), which the writer counts once for this and rho.npy's type.
std::string atlas_json(const AtlasInput& in, const RhoHistogram& rho);
// regions.csv, a megabyte at a time through `sink`.
void write_regions_csv(const ByteSink& sink, const AtlasInput& in);

// Writes DIR whole: every file into a sibling staging directory, then one
// rename (an existing DIR, with `overwrite`, is replaced only then). Throws
// OutputError (DIR exists without `overwrite`, a full disk, a permission);
// nothing is left at DIR on failure.
void write_atlas_dir(const std::string& dir, const AtlasInput& in, bool overwrite);
// The check made before any work: throws as write_atlas_dir would for DIR itself.
void check_atlas_dir(const std::string& dir, bool overwrite);

}  // namespace rrcf
