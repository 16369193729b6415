#pragma once
// UTF-8 validity (private to src/): YAML inputs must be UTF-8, and error lines
// and reports must stay UTF-8 whatever bytes an input held.
#include <cstddef>
#include <string_view>

namespace rrcf::utf8 {

// The length of the valid UTF-8 sequence starting at text[at] (1 to 4), or 0
// when the byte there starts none (a stray continuation, an overlong form, a
// surrogate, a code point past U+10FFFF, a truncated sequence).
std::size_t sequence_at(std::string_view text, std::size_t at);

// The offset of the first byte that is not valid UTF-8, or text.size().
std::size_t first_invalid(std::string_view text);

}  // namespace rrcf::utf8
