#include "rrcf/decision_margin.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "rrcf/clear_winner.hpp"

namespace rrcf {

namespace {

// One state's margin from its row of scores; the tied actions into `tied` where given.
double margin_of(const float* scores, std::size_t actions, ActionId chosen, std::vector<ActionId>* tied) {
    const auto c = static_cast<std::size_t>(chosen);
    // In float, as the argmax compared them; the difference in double, exactly.
    float best_other = -std::numeric_limits<float>::infinity();
    for (std::size_t a = 0; a < actions; ++a) {
        if (a == c) continue;
        best_other = std::max(best_other, scores[a]);
        if (tied && scores[a] == scores[c]) tied->push_back(static_cast<ActionId>(a));
    }
    return static_cast<double>(scores[c]) - static_cast<double>(best_other);
}

bool has_margin(ActionId chosen, std::size_t actions) {
    return chosen >= 0 && static_cast<std::size_t>(chosen) < actions;
}

}  // namespace

std::optional<DecisionMargin> decision_margin(Policy& policy, const Spec& spec, StateIndex s, ActionId chosen) {
    const std::size_t actions = scored_actions(spec);
    if (actions < 2 || !has_margin(chosen, actions)) return std::nullopt;
    std::vector<float> scores(actions);
    const StateIndex one[] = {s};
    if (!policy.scores(one, scores)) return std::nullopt;
    DecisionMargin m;
    m.margin = margin_of(scores.data(), actions, chosen, &m.tied);
    return m;
}

bool decision_margins(Policy& policy, const Spec& spec, std::span<const StateIndex> states,
                      std::span<const ActionId> chosen, std::span<double> out) {
    const std::size_t actions = scored_actions(spec);
    if (actions < 2) return false;
    std::vector<StateIndex> asked;  // the states with a margin, in order
    for (std::size_t i = 0; i < states.size(); ++i)
        if (has_margin(chosen[i], actions)) asked.push_back(states[i]);
    std::vector<float> scores(asked.size() * actions);
    if (!asked.empty() && !policy.scores(asked, scores)) return false;
    std::size_t row = 0;
    for (std::size_t i = 0; i < states.size(); ++i)
        out[i] = has_margin(chosen[i], actions) ? margin_of(&scores[actions * row++], actions, chosen[i], nullptr)
                                                : std::numeric_limits<double>::quiet_NaN();
    return true;
}

}  // namespace rrcf
