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

// Loads the policy for the spec's space and actions. Table entries are checked
// against the spec as they are read (CSV, YAML, JSON) or when asked for (NPY,
// memory-mapped, so a billion-entry table costs nothing up front).
std::unique_ptr<Policy> load_policy(const Spec& spec, const PolicyFile& file);

}  // namespace rrcf
