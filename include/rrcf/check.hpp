#pragma once
// `rrcf check`: what a spec and a policy look like together, before a long run.
#include <map>
#include <optional>
#include <string>

#include "rrcf/network.hpp"
#include "rrcf/policy_file.hpp"
#include "rrcf/spec.hpp"

namespace rrcf {

struct CheckResult {
    std::optional<NetworkSummary> network;                       // ONNX policies only
    std::optional<std::map<ActionId, std::uint64_t>> histogram;  // spaces up to the threshold
};

// Loads everything and asks the policy for every state when the space is at
// most options.materialize_threshold; throws rrcf::Error on any mismatch.
CheckResult check_policy(const Spec& spec, const PolicyFile& file, const PolicyOptions& options);
std::string check_text(const Spec& spec, const PolicyFile& file, const CheckResult& result);

}  // namespace rrcf
