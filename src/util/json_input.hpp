#pragma once
// The one way rrcf parses JSON it reads (private to src/): reports, seed lists,
// batch files, checkpoint headers, a policy program's lines. Nesting is bounded
// (rrcf's own code copies and prints values recursively, so a value nested 10^6
// deep would overflow the stack), and an object naming a key twice is refused:
// other readers resolve duplicates another way, so either answer could be wrong.
#include <nlohmann/json.hpp>

#include <stdexcept>
#include <string>
#include <string_view>

namespace rrcf::json_input {

// No file rrcf writes nests deeper than 8; a tenth of a stack frame per level.
inline constexpr int kMaxDepth = 64;

// What is wrong with the text, for the caller to put in its own error line
// (which names the file and line the text came from).
struct Refused : std::runtime_error {
    enum class Kind { syntax, depth, duplicate_key };
    Refused(Kind k, const std::string& what) : std::runtime_error(what), kind(k) {}
    Kind kind;
};

// One JSON value (surrounding white space allowed); throws Refused for a syntax
// error or a number out of range ("not valid JSON (truncated or damaged)"),
// nesting deeper than max_depth ("nested more than 64 deep"), or a key repeated
// within one object ("key 'x' twice in one object").
nlohmann::ordered_json parse(std::string_view text, int max_depth = kMaxDepth);

}  // namespace rrcf::json_input
