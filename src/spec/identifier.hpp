#pragma once
// Names usable in specs and expressions: letters, digits and _, not starting with a digit (private to src/).
#include <cctype>
#include <string_view>

namespace rrcf {

inline bool is_identifier(std::string_view s) {
    if (s.empty() || !(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
    for (char c : s)
        if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
    return true;
}

}  // namespace rrcf
