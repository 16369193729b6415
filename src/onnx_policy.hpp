#pragma once
// A network as a policy (private to src/).
#include <memory>

#include "rrcf/check.hpp"
#include "rrcf/policy.hpp"
#include "rrcf/policy_file.hpp"

namespace rrcf {

// The raw network policy: encodes states, runs them `batch` at a time, reads
// actions; no cache (load_policy puts one in front).
std::unique_ptr<Policy> load_onnx_policy(const Spec& spec, const std::string& path, const PolicyOptions& options);

NetworkSummary describe_onnx(const Spec& spec, const std::string& path, const PolicyOptions& options);

}  // namespace rrcf
