#pragma once
// "Did you mean ...?": the candidate nearest a misspelt word (after ninja's
// SpellcheckString), for commands, flags, enum values and spec keys.
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace rrcf {

// Edits (insertions, deletions, replacements) between two words.
std::size_t edit_distance(std::string_view a, std::string_view b);

// A candidate equal to `word` but for case, else the candidate with the fewest
// edits from it, when it is near enough to be a plausible misspelling (at most
// 3 edits, and fewer than half of its letters); the first such one on ties.
std::optional<std::string> nearest_word(std::string_view word, const std::vector<std::string>& candidates);

// "did you mean 'x'? " when one is near, else "".
std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates);

}  // namespace rrcf
