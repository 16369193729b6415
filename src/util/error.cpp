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
    // becomes a space, any other control byte (NUL included, which would cut
    // the line) and any byte that is not UTF-8 \xNN.
    std::string printable;
    const char* const hex = "0123456789abcdef";
    for (std::size_t i = 0; i < s.size();) {
        const char c = s[i];
        const auto u = static_cast<unsigned char>(c);
        const std::size_t n = utf8::sequence_at(s, i);
        if (c == '\n' || c == '\r') {
            printable += ' ';
        } else if (n == 0 || u < 0x20 || u == 0x7f) {
            printable += {'\\', 'x', hex[u >> 4], hex[u & 15]};
        } else {
            printable.append(s, i, n);
            i += n;
            continue;
        }
        ++i;
    }
    return printable;
}
}  // namespace

Error::Error(std::string file, int line, std::string what, std::string hint)
    : std::runtime_error(compose(file, line, what, hint)), file_(std::move(file)), line_(line),
      message_(std::move(what)), hint_(std::move(hint)) {}

std::string Error::one_line() const { return std::runtime_error::what(); }

}  // namespace rrcf
