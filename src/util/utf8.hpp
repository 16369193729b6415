#pragma once
// UTF-8 validity (private to src/): YAML inputs must be UTF-8, and error lines
// and reports must stay UTF-8 whatever bytes an input held.
#include <cstddef>
#include <string>
#include <string_view>

namespace rrcf::utf8 {

// The length of the valid UTF-8 sequence starting at text[at] (1 to 4), or 0
// when the byte there starts none (a stray continuation, an overlong form, a
// surrogate, a code point past U+10FFFF, a truncated sequence).
std::size_t sequence_at(std::string_view text, std::size_t at);

// The offset of the first byte that is not valid UTF-8, or text.size().
std::size_t first_invalid(std::string_view text);

// Text from an input made safe for a terminal and one line of a log: every C0
// control byte but those in `kept` (say "\n" for a multi-line report), DEL and
// each byte that is not UTF-8 as \xNN; the C1 controls (U+0080..U+009F: CSI is
// U+009B) and the bidirectional overrides and isolates (U+202A..U+202E,
// U+2066..U+2069, which reorder what a reader sees) as \uNNNN. The one function
// every text rrcf prints from its inputs goes through (error lines, text reports).
std::string printable(std::string_view text, std::string_view kept = {});

}  // namespace rrcf::utf8
