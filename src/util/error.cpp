#include "rrcf/error.hpp"

#include "util/utf8.hpp"

namespace rrcf {

namespace {
std::string compose(const std::string& file, int line, const std::string& what, const std::string& hint) {
    std::string s;
    s.append(file.empty() ? "rrcf" : file);
    if (line > 0) s.append(":").append(std::to_string(line));
    s.append(": ").append(what);
    if (!hint.empty()) s.append(" (").append(hint).append(")");
    // One printable UTF-8 line whatever the inputs contained: a line break
    // becomes a space, any other control (NUL included, which would cut the
    // line; the C1 ones and bidirectional overrides too) and any byte that is
    // not UTF-8 an escape.
    for (char& c : s)
        if (c == '\n' || c == '\r') c = ' ';
    return utf8::printable(s);
}
}  // namespace

Error::Error(std::string file, int line, std::string what, std::string hint)
    : std::runtime_error(compose(file, line, what, hint)), file_(std::move(file)), line_(line),
      message_(std::move(what)), hint_(std::move(hint)) {}

std::string Error::one_line() const { return std::runtime_error::what(); }

}  // namespace rrcf
