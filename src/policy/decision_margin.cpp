#include "rrcf/decision_margin.hpp"

#include <algorithm>
#include <limits>

#include "rrcf/clear_winner.hpp"

namespace rrcf {

std::optional<DecisionMargin> decision_margin(Policy& policy, const Spec& spec, StateIndex s, ActionId chosen) {
    const std::size_t actions = scored_actions(spec);
    if (actions < 2 || chosen < 0 || static_cast<std::size_t>(chosen) >= actions) return std::nullopt;
    std::vector<float> scores(actions);
    const StateIndex one[] = {s};
    if (!policy.scores(one, scores)) return std::nullopt;
    DecisionMargin m;
    // In float, as the argmax compared them; the difference in double, exactly.
    float best_other = -std::numeric_limits<float>::infinity();
    for (std::size_t a = 0; a < actions; ++a) {
        if (a == static_cast<std::size_t>(chosen)) continue;
        best_other = std::max(best_other, scores[a]);
        if (scores[a] == scores[static_cast<std::size_t>(chosen)]) m.tied.push_back(static_cast<ActionId>(a));
    }
    m.margin = static_cast<double>(scores[static_cast<std::size_t>(chosen)]) - static_cast<double>(best_other);
    return m;
}

}  // namespace rrcf
