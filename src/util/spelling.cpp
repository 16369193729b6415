#include "rrcf/spelling.hpp"

#include <algorithm>
#include <cctype>
#include <numeric>

namespace rrcf {

std::size_t edit_distance(std::string_view a, std::string_view b) {
    // The optimal string alignment distance: Levenshtein's edits plus the swap of
    // two adjacent letters as one ("rnage" is one edit from "range", two from
    // "name"), three rows of the table at a time.
    std::vector<std::size_t> before(b.size() + 1), above(b.size() + 1), row(b.size() + 1);
    std::iota(above.begin(), above.end(), std::size_t{0});
    for (std::size_t i = 1; i <= a.size(); ++i) {
        row[0] = i;
        for (std::size_t j = 1; j <= b.size(); ++j) {
            row[j] = std::min({above[j] + 1, row[j - 1] + 1, above[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
            if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
                row[j] = std::min(row[j], before[j - 2] + 1);
        }
        std::swap(before, above);
        std::swap(above, row);
    }
    return above[b.size()];
}

namespace {

bool same_ignoring_case(std::string_view a, std::string_view b) {
    return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
               return std::tolower(static_cast<unsigned char>(x)) == std::tolower(static_cast<unsigned char>(y));
           });
}

}  // namespace

std::optional<std::string> nearest_word(std::string_view word, const std::vector<std::string>& candidates) {
    // A word that differs only in case is what was meant, however short ('p' for 'P').
    for (const std::string& c : candidates)
        if (same_ignoring_case(word, c)) return c;
    std::optional<std::string> best;
    std::size_t best_distance = 4;  // at most 3 edits
    for (const std::string& c : candidates) {
        const std::size_t d = edit_distance(word, c);
        if (d < best_distance && 2 * d < std::max(word.size(), c.size())) {
            best = c;
            best_distance = d;
        }
    }
    return best;
}

std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates) {
    const auto near = nearest_word(word, candidates);
    return near ? "did you mean '" + *near + "'? " : std::string();
}

}  // namespace rrcf
