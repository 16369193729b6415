#pragma once
// `rrcf check`: what a spec (and a policy) look like, before a long run.
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "rrcf/network.hpp"
#include "rrcf/policy_file.hpp"
#include "rrcf/spec.hpp"

namespace rrcf {

// Spaces up to this many states get their valid states counted by `check`.
inline constexpr StateIndex kCountValidLimit = 100'000'000;

struct SpecCheck {
    std::optional<StateIndex> valid_states;  // nullopt past kCountValidLimit (with constraints)
};

struct CheckResult {
    SpecCheck spec;
    std::optional<NetworkSummary> network;                       // ONNX policies only
    std::vector<PolicySetting> settings;                         // the policy's effective settings, with sources
    std::optional<std::map<ActionId, std::uint64_t>> histogram;  // spaces up to the threshold
};

// Counts the valid states (every state when there are no constraints).
SpecCheck check_spec(const Spec& spec);
std::string check_spec_text(const Spec& spec, const SpecCheck& check);

// Loads everything and asks the policy for every state when the space is at
// most options.materialize_threshold; throws rrcf::Error on any mismatch.
CheckResult check_policy(const Spec& spec, const PolicyFile& file, const PolicyOptions& options);
std::string check_text(const Spec& spec, const PolicyFile& file, const CheckResult& result);

}  // namespace rrcf
