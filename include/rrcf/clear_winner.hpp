#pragma once
// --min-margin M: a state takes an action only when that action wins clearly,
// by at least M over every other action's score (an exact tie never does). A
// state without a clear winner takes the pseudo-action `no-clear-winner`, one
// past the spec's actions, so that a region is the states where a0 wins
// clearly, and its counterfactuals include the states where a0 is no longer a
// clear winner. Needs a policy with scores (Policy::scores: a network).
#include <memory>
#include <string>

#include "rrcf/policy.hpp"
#include "rrcf/spec.hpp"

namespace rrcf {

inline constexpr const char* kNoClearWinner = "no-clear-winner";

// The actions a policy scores: the spec's, less the pseudo-action when it has one.
std::size_t scored_actions(const Spec& spec);

// The spec with the pseudo-action appended (its id is the spec's action count).
// Throws when an action of the spec already has its name.
Spec with_no_clear_winner(Spec spec, const std::string& spec_path);

// `inner`, loaded for `base` (the spec without the pseudo-action, kept alive as
// long as `inner`), answering only its clear winners. act() throws, naming
// `policy_path`, when the policy gives no scores.
std::unique_ptr<Policy> clear_winners_only(std::shared_ptr<const Spec> base, std::unique_ptr<Policy> inner,
                                           double min_margin, const std::string& policy_path);

}  // namespace rrcf
