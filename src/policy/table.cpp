#include "policy/table.hpp"

#include <algorithm>

#include "policy/word_mask.hpp"
#include "rrcf/error.hpp"

namespace rrcf {

TablePolicy::TablePolicy(const Spec& spec, std::string path)
    : space_(spec.space), path_(std::move(path)), dense_(spec.space.size <= kDenseLimit) {
    if (dense_) table_.assign(spec.space.size, kMissing);
}

int TablePolicy::set(StateIndex s, ActionId a, int line) {
    if (dense_) {
        if (table_[s] != kMissing) return lines_[s];
        table_[s] = static_cast<std::int16_t>(a);
    } else {
        if (hashed_.count(s)) return lines_[s];
        hashed_[s] = a;
    }
    lines_[s] = line;
    return 0;
}

// Dense tables only; a missing entry (-1) never equals an action, so act() meets it.
bool TablePolicy::action_word(std::uint64_t word, ActionId action, std::uint64_t& mask) {
    if (!dense_ || word >= (space_.size + 63) / 64) return false;
    const std::size_t n = static_cast<std::size_t>(std::min<StateIndex>(64, space_.size - word * 64));
    mask = equal_mask(table_.data() + word * 64, n, action);
    return true;
}

void TablePolicy::act(std::span<const StateIndex> states, std::span<ActionId> actions) {
    for (std::size_t i = 0; i < states.size(); ++i) {
        ActionId a = kMissing;
        if (dense_) {
            a = table_[states[i]];
        } else if (auto it = hashed_.find(states[i]); it != hashed_.end()) {
            a = it->second;
        }
        if (a == kMissing)
            throw Error(path_,
                        "state " + state_text(space_, states[i]) + " (index " + std::to_string(states[i]) +
                            ") is not in the table",
                        kTableHint);
        actions[i] = a;
    }
}

void check_action_count(const Spec& spec, const std::string& path) {
    if (spec.actions.size() > 32767) throw Error(path, "tables support at most 32767 actions", "declare fewer actions");
}

}  // namespace rrcf
