#pragma once
// Checkpoints: a stopped search saved to a file and read back to go on with it.
// The file carries the key of the question it answers (spec, policy, seed, mode
// and bounds), so a continuation is never applied to another question.
#include <optional>
#include <string>

#include "rrcf/policy_file.hpp"
#include "rrcf/search.hpp"
#include "rrcf/spec.hpp"

namespace rrcf {

// What must be equal for a continuation to apply; budgets are not part of it.
struct CheckpointKey {
    std::string spec_sha256;     // of the spec file's bytes
    std::string policy_sha256;   // of the policy file's bytes
    std::string sidecar_sha256;  // of a network's side-car, "" when there is none
    std::string observation;     // the observation flags given (tensor names, encoding, action_from)
    std::string agent;           // Markov games: the agent's name ("" without agents)
    StateIndex seed = 0;
    std::string mode;
    std::optional<Distance> max_distance;
    std::optional<std::uint64_t> max_depth;
};

CheckpointKey checkpoint_key(const Spec& spec, const PolicyFile& policy, const PolicyOptions& policy_options,
                             StateIndex seed, const SearchOptions& search);

// Writes atomically (binary, little-endian, with a SHA-256 of its body).
void write_checkpoint(const std::string& path, const CheckpointKey& key, const Continuation& continuation,
                      bool overwrite);

// Throws rrcf::Error naming the file when it is not a checkpoint, is damaged,
// or was made for another question (saying which part differs from `expected`).
Continuation read_checkpoint(const std::string& path, const CheckpointKey& expected);

}  // namespace rrcf
