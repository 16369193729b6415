#pragma once
// Policies stored in files: tables (CSV, YAML/JSON index maps, NPY arrays).
// Loading turns a file into a Policy; the search never sees the file.
#include <memory>
#include <optional>
#include <string>

#include "rrcf/policy.hpp"
#include "rrcf/spec.hpp"

namespace rrcf {

enum class PolicyFormat { csv, yaml, json, npy, onnx };
const char* to_string(PolicyFormat format);

struct PolicyFile {
    std::string path;
    PolicyFormat format = PolicyFormat::csv;
    std::string sha256;  // of the file's bytes
};

// The format from `override` (a --policy-format name) or else from the extension;
// also hashes the file. Throws rrcf::Error for an unknown format or a missing file.
PolicyFile identify_policy_file(const std::string& path, const std::string& override_format = {});

enum class Materialize { automatic, always, never };

// How network policies are run; tables ignore these.
struct PolicyOptions {
    ObservationConfig observation;       // flags: override the spec and the side-car
    std::size_t batch_size = 1024;       // states per network call
    Materialize materialize = Materialize::automatic;
    StateIndex materialize_threshold = 1'000'000;  // automatic: whole table when |S| <= this
};

// Loads the policy for the spec's space and actions. Table entries are checked
// against the spec as they are read (CSV, YAML, JSON) or when asked for (NPY,
// memory-mapped, so a billion-entry table costs nothing up front). A network
// (ONNX) sits behind a cache, so every state costs one inference per process;
// with materialization its whole table is computed up front, in batches.
std::unique_ptr<Policy> load_policy(const Spec& spec, const PolicyFile& file, const PolicyOptions& options = {});

// The policy's action in every state of the space (for pictures and checks);
// kInvalidState for the states the spec's constraints rule out (never asked).
inline constexpr ActionId kInvalidState = -1;
std::vector<ActionId> all_actions(const Spec& spec, const PolicyFile& file, const PolicyOptions& options = {});

// Whether a network's whole table is computed up front for this space.
bool materializes(const Spec& spec, const PolicyOptions& options);

// The side-car of a network: PATH + ".yaml", read when it exists.
std::string sidecar_path(const std::string& policy_path);

}  // namespace rrcf
