#pragma once
// Batch explanations over a seed list: one policy (and one shared answer
// cache) for every seed, seeds spread over threads, results written so that a
// crash loses nothing: DIR/reports/<id>.json (the explain report), failed
// seeds in DIR/errors/<id>.json, DIR/summary.csv and DIR/summary.jsonl (one row
// per seed, in seed order, each appended only once its report is on disk), and
// DIR/batch.json (what the batch is, and whether it is done).
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "rrcf/policy.hpp"
#include "rrcf/policy_file.hpp"
#include "rrcf/region_output.hpp"
#include "rrcf/search.hpp"
#include "rrcf/seeds.hpp"
#include "rrcf/spec.hpp"

namespace rrcf {

struct Shard {
    std::size_t index = 0;  // K
    std::size_t count = 1;  // N: this shard takes the seeds whose position % N == K
};

// "K/N"; throws rrcf::Error naming --shard.
Shard parse_shard(const std::string& text);
// --shard auto: SLURM_ARRAY_TASK_ID (minus SLURM_ARRAY_TASK_MIN) of
// SLURM_ARRAY_TASK_COUNT, or JOB_COMPLETION_INDEX of `count` (Kubernetes).
Shard shard_from_environment(std::optional<std::size_t> count);

enum class Progress { automatic, quiet };  // automatic: a bar on a terminal, else a log line per 10%

struct BatchOptions {
    std::string out_dir;
    std::string seeds_source;
    SearchOptions search;
    unsigned jobs = 0;  // 0: all cores
    bool resume = false;
    Shard shard;
    Progress progress = Progress::automatic;
    RegionOutput region_output = RegionOutput::automatic;  // list, summary or automatic (no masks in batches)
    bool render = false;                                   // also DIR/reports/<id>.svg
    // Test hook: stop the process (as a crash would) after this many seeds are committed.
    std::optional<std::size_t> die_after;
};

struct BatchResult {
    std::size_t seeds = 0;  // in this shard
    std::size_t ok = 0;
    std::size_t failed = 0;                           // errors and budget stops
    std::size_t resumed = 0;                          // found done on disk
    std::optional<std::uint64_t> policy_evaluations;  // network inferences, for cached policies
    bool interrupted = false;  // options.search.interrupt was set: in-flight seeds were abandoned, not recorded
};

// Throws rrcf::Error for an output directory that cannot be used (exists
// without --resume, holds another batch). Per-seed failures are results.
BatchResult run_batch(const Spec& spec, const PolicyFile& file, Policy& policy, const std::vector<Seed>& seeds,
                      const BatchOptions& options);

// Joins shard directories into one batch directory; throws rrcf::Error naming
// the seed when one is missing or appears twice.
void merge_batches(const std::vector<std::string>& dirs, const std::string& out_dir);

}  // namespace rrcf
