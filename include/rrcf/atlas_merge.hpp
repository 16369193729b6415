#pragma once
// An atlas over many machines (docs/atlas.md, "Over many machines"): each
// machine asks the policy for one shard's states (ask_atlas_shard, written by
// write_atlas_shard_dir), and one machine merges the shards: it checks them
// (one spec, one policy, one count, every shard once), joins their actions and
// finishes the atlas from them (the distance transform and the labelling ask
// no policy), writing the files a single machine's `rrcf atlas` writes, byte
// for byte.
#include <atomic>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "rrcf/atlas.hpp"
#include "rrcf/atlas_shard.hpp"
#include "rrcf/batch.hpp"
#include "rrcf/state_filter.hpp"

namespace rrcf {

// Shard `shard` of the space: its valid states' actions, asked `batch_size` at
// a time (the rest -1); `progress(done, total)` after each call. nullopt when
// `interrupt` was set. Throws as the policy does.
std::optional<AtlasShard> ask_atlas_shard(const Spec& spec, Policy& policy, const StateFilter* validity, Shard shard,
                                          std::size_t batch_size, const std::atomic<bool>* interrupt,
                                          const std::function<void(std::uint64_t, std::uint64_t)>& progress = {});

// The shards' directories merged into the atlas directory `out`, as
// write_streamed_atlas_dir writes it; `options` as for compute_atlas (jobs,
// slab_bytes, interrupt, progress; validity, batch_size, stream and actions
// are set here). Throws rrcf::Error naming the directory at fault (a shard
// missing or given twice, of another spec, policy or count, a damaged one, an
// action where the spec rules the state out or none where it allows it).
// Returns the atlas (interrupted: nothing written).
Atlas merge_atlas_shards(const std::vector<std::string>& dirs, const Spec& spec, const std::string& out, bool overwrite,
                         AtlasOptions options);

}  // namespace rrcf
