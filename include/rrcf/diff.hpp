#pragma once
// Comparing explanations by content: two reports, or two batch directories
// seed by seed. Seed action, region set, minimal and boundary counterfactuals,
// rho, status and completeness count; stats, timing, tool version, policy
// identity and limits do not.
#include <string>

namespace rrcf {

struct DiffResult {
    bool equal = true;
    std::size_t compared = 0;  // seeds compared
    std::size_t differing = 0;
    std::size_t partial = 0;  // compared only in part: a list left out (summary) or cut short
    std::string text;         // what differs, per seed, for a person
};

// Throws rrcf::Error when a path is missing, unreadable, or the two are not of one kind.
DiffResult diff_explanations(const std::string& a, const std::string& b);

}  // namespace rrcf
