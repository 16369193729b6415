#include "rrcf/error.hpp"

namespace rrcf {

namespace {
std::string compose(const std::string& file, int line, const std::string& what, const std::string& hint) {
    std::string s;
    s.append(file.empty() ? "rrcf" : file);
    if (line > 0) s.append(":").append(std::to_string(line));
    s.append(": ").append(what);
    if (!hint.empty()) s.append(" (").append(hint).append(")");
    // One printable line whatever the inputs contained: a line break becomes a
    // space, any other control byte (NUL included, which would cut the line) \xNN.
    std::string printable;
    for (const char c : s) {
        const auto u = static_cast<unsigned char>(c);
        if (c == '\n' || c == '\r') {
            printable += ' ';
        } else if (u < 0x20 || u == 0x7f) {
            const char* const hex = "0123456789abcdef";
            printable += {'\\', 'x', hex[u >> 4], hex[u & 15]};
        } else {
            printable += c;
        }
    }
    return printable;
}
}  // namespace

Error::Error(std::string file, int line, std::string what, std::string hint)
    : std::runtime_error(compose(file, line, what, hint)), file_(std::move(file)), line_(line),
      message_(std::move(what)), hint_(std::move(hint)) {}

std::string Error::one_line() const { return std::runtime_error::what(); }

}  // namespace rrcf
