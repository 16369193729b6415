#pragma once
// Policies stored in files: tables (CSV, YAML/JSON index maps, NPY arrays) and
// networks (ONNX). Each format is one row of the format table
// (src/policy/formats.cpp); loading turns a file into a Policy, and the search
// never sees the file.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "rrcf/names.hpp"
#include "rrcf/policy.hpp"
#include "rrcf/policy_options.hpp"
#include "rrcf/spec.hpp"

namespace rrcf {

// A --policy value that is a command line rather than a file: exec:CMD.
inline constexpr const char* kExecPrefix = "exec:";

struct PolicyFile {
    std::string path;    // a file, or exec:CMD
    std::string format;  // the name of its row in the format table: csv, yaml, json, npy, onnx, exec
    std::string sha256;  // of the file's bytes (a program's: of its command and the files it names)
};

// The format from `override_format` (a --policy-format name) or else from the
// extension (exec for exec:CMD); also hashes the file. Throws rrcf::Error for
// an unknown format or a missing file.
PolicyFile identify_policy_file(const std::string& path, const std::string& override_format = {});

// "csv|yaml|...|exec" and ".csv, .yaml/.yml, ... or .exec.yaml/.exec.yml", for help.
std::string policy_format_names();
std::string policy_format_extensions();

// Whether the policy computes its answers per call, a network or a program (not
// a table read from memory): answers cached, asked in batches, materialized.
bool is_computed(const PolicyFile& file);

// Loads the policy for the spec's space and actions. Table entries are checked
// against the spec as they are read (CSV, YAML, JSON) or when asked for (NPY,
// memory-mapped, so a billion-entry table costs nothing up front). A network
// (ONNX) sits behind a cache, so every state costs one inference per process;
// with materialization its whole table is computed up front, in batches.
std::unique_ptr<Policy> load_policy(const Spec& spec, const PolicyFile& file, const PolicyOptions& options = {});

// The policy's action in every state of the space (for pictures and checks);
// kInvalidState for the states the spec's constraints rule out (never asked).
// Throws rrcf::Error past options.materialize_threshold states.
std::vector<ActionId> all_actions(const Spec& spec, const PolicyFile& file, const PolicyOptions& options = {});
std::vector<ActionId> all_actions(const Spec& spec, Policy& policy);

}  // namespace rrcf
