#pragma once
// One machine's part of an atlas (docs/atlas.md, "Over many machines"): the
// actions of the states of one contiguous index range, as `rrcf atlas --shard
// K/N --out DIR` writes them, DIR/atlas-shard.json (schema rrcf.atlas-shard/1:
// the spec, the policy's identity and settings, K, N and the range) and
// DIR/action.npy (the range's actions, -1 for an invalid state, of the type
// the whole atlas' action.npy has). Written whole or not at all; read back by
// one validating reader, which refuses a damaged or foreign shard.
#include <cstdint>
#include <string>
#include <vector>

#include "rrcf/policy.hpp"
#include "rrcf/policy_file.hpp"
#include "rrcf/spec.hpp"

namespace rrcf {

// Shard `index` of `count` holds states [first, end): the space cut into
// `count` ranges as even as integers allow (the last states % count one state longer).
struct AtlasShardRange {
    StateIndex first = 0, end = 0;
};
AtlasShardRange atlas_shard_range(StateIndex states, std::size_t index, std::size_t count);

struct AtlasShard {
    std::size_t index = 0, count = 1;
    AtlasShardRange range;
    PolicyFile policy;  // as recorded: path, format, sha256
    std::vector<PolicySetting> settings;
    std::vector<std::int16_t> actions;  // per state of the range; -1 for an invalid one
};

// Writes DIR whole (a sibling staging directory, then one rename; an existing
// shard or atlas DIR replaced only with `overwrite`). Throws OutputError.
void write_atlas_shard_dir(const std::string& dir, const Spec& spec, const AtlasShard& shard, bool overwrite);

// A shard directory of `spec`: throws rrcf::Error naming the file and what is
// wrong (not a shard, another spec, a range that is not shard K of N, an
// action.npy that is not the one recorded, an action outside the spec's).
AtlasShard read_atlas_shard_dir(const std::string& dir, const Spec& spec);

// Whether DIR holds an atlas-shard.json (what `rrcf merge` tells shards by).
bool is_atlas_shard_dir(const std::string& dir);

}  // namespace rrcf
