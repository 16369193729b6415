#include "rrcf/clear_winner.hpp"

#include <algorithm>
#include <sstream>
#include <vector>

#include "rrcf/error.hpp"

namespace rrcf {

std::size_t scored_actions(const Spec& spec) {
    const bool pseudo = !spec.actions.empty() && spec.actions.back() == kNoClearWinner;
    return spec.actions.size() - (pseudo ? 1 : 0);
}

Spec with_no_clear_winner(Spec spec, const std::string& spec_path) {
    if (std::find(spec.actions.begin(), spec.actions.end(), kNoClearWinner) != spec.actions.end())
        throw Error(spec_path, std::string("an action is named ") + kNoClearWinner + ", the name --min-margin gives",
                    "rename that action");
    spec.actions.push_back(kNoClearWinner);
    return spec;
}

namespace {

// The spec the inner policy was loaded for, as a base listed before
// ForwardingPolicy, so that it is destroyed after the inner policy.
struct SpecOwner {
    std::shared_ptr<const Spec> spec;
};

class ClearWinnerPolicy final : private SpecOwner, public ForwardingPolicy {
public:
    ClearWinnerPolicy(std::shared_ptr<const Spec> base, std::unique_ptr<Policy> inner, double min_margin,
                      std::string path)
        : SpecOwner{std::move(base)},
          ForwardingPolicy(std::move(inner)),
          actions_(spec->actions.size()),
          min_margin_(min_margin),
          path_(std::move(path)) {}

    void act(std::span<const StateIndex> states, std::span<ActionId> out) override {
        std::vector<float> scores(states.size() * actions_);
        if (!inner().scores(states, scores))
            throw Error(path_, "--min-margin needs the policy's scores, and this policy gives only actions",
                        "use a network whose action is the argmax of its outputs, or drop --min-margin");
        for (std::size_t i = 0; i < states.size(); ++i) out[i] = clear_winner(scores.data() + i * actions_);
    }

    // Its answers are not the inner policy's.
    bool action_word(std::uint64_t, ActionId, std::uint64_t&) override { return false; }
    // A box whose bounds give one action a lead above the margin (strictly, so
    // never a tie) is that action's clear winner at every state; the
    // pseudo-action is never proved for a box.
    std::optional<ActionId> box_action(const Box& box, double margin) override {
        return inner().box_action(box, std::max(margin, min_margin_));
    }

    std::vector<PolicySetting> settings() const override {
        auto s = inner().settings();
        std::ostringstream m;
        m << min_margin_;
        s.push_back({"min_margin", m.str(), SettingSource::flag});
        return s;
    }

private:
    // The first highest score's action (the argmax a network's act() takes),
    // or the pseudo-action when it wins by less than the margin or ties.
    ActionId clear_winner(const float* score) const {
        const std::size_t best = static_cast<std::size_t>(std::max_element(score, score + actions_) - score);
        for (std::size_t a = 0; a < actions_; ++a) {
            if (a == best) continue;
            if (score[a] == score[best] ||
                static_cast<double>(score[best]) - static_cast<double>(score[a]) < min_margin_)
                return static_cast<ActionId>(actions_);
        }
        return static_cast<ActionId>(best);
    }

    std::size_t actions_;
    double min_margin_;
    std::string path_;
};

}  // namespace

std::unique_ptr<Policy> clear_winners_only(std::shared_ptr<const Spec> base, std::unique_ptr<Policy> inner,
                                           double min_margin, const std::string& policy_path) {
    return std::make_unique<ClearWinnerPolicy>(std::move(base), std::move(inner), min_margin, policy_path);
}

}  // namespace rrcf
