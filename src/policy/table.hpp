#pragma once
// A state -> action table read into memory (private to src/): dense over the
// index when the space has at most 2^26 states, hashed otherwise. The CSV and
// index-map loaders fill it; every row is checked as it is set.
#include <cstdint>
#include <span>
#include <string>
#include <unordered_map>
#include <vector>

#include "rrcf/policy.hpp"
#include "rrcf/spec.hpp"

namespace rrcf {

inline constexpr const char* kTableHint = "every state of the spec needs an entry";

class TablePolicy final : public Policy {
public:
    static constexpr StateIndex kDenseLimit = StateIndex{1} << 26;
    TablePolicy(const Spec& spec, std::string path);

    // Returns the line of an earlier entry for the same state, or 0.
    int set(StateIndex s, ActionId a, int line);
    void done_loading() { lines_.clear(); }
    // Throws rrcf::Error naming the first state that has no entry.
    void act(std::span<const StateIndex> states, std::span<ActionId> actions) override;
    bool answers_from_memory() const override { return true; }
    bool action_word(std::uint64_t word, ActionId action, std::uint64_t& mask) override;

private:
    static constexpr std::int16_t kMissing = -1;
    const Space& space_;
    std::string path_;
    bool dense_;
    std::vector<std::int16_t> table_;
    std::unordered_map<StateIndex, ActionId> hashed_;
    std::unordered_map<StateIndex, int> lines_;  // while loading, for duplicate messages
};

// Tables store actions as int16: refuse specs with more.
void check_action_count(const Spec& spec, const std::string& path);

}  // namespace rrcf
