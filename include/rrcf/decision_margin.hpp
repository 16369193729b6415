#pragma once
// How firmly a policy took its decision at a state: its score for the chosen
// action minus the best score of any other action (a network's logits or
// Q-values), and the actions scoring exactly as the chosen one. Only policies
// that supply scores (Policy::scores) have one.
#include <cstddef>
#include <optional>
#include <span>
#include <vector>

#include "rrcf/policy.hpp"
#include "rrcf/spec.hpp"

namespace rrcf {

struct DecisionMargin {
    double margin = 0;           // the chosen action's score minus the best other's; 0 on an exact tie
    std::vector<ActionId> tied;  // the other actions whose score equals the chosen one's, ascending
};

// At state s, where the policy chose `chosen` of the spec's actions; nullopt
// when the policy supplies no scores, there is no other action, or `chosen` is
// --min-margin's no-clear-winner (no score of its own). Throws as act().
std::optional<DecisionMargin> decision_margin(Policy& policy, const Spec& spec, StateIndex s, ActionId chosen);

// The margins of many states at once, with one scores() call: out[i] is
// decision_margin(policy, spec, states[i], chosen[i])->margin, NaN where there
// is none (chosen[i] < 0, as an atlas marks an invalid state, or --min-margin's
// no-clear-winner). False, `out` untouched, when the policy supplies no scores
// or the spec has fewer than two scored actions. Throws as act().
bool decision_margins(Policy& policy, const Spec& spec, std::span<const StateIndex> states,
                      std::span<const ActionId> chosen, std::span<double> out);

}  // namespace rrcf
