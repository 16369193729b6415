#include "render/text_metrics.hpp"

#include <algorithm>
#include <cstdint>

namespace rrcf::picture {

namespace {

struct Advance {
    char32_t code;
    std::uint16_t regular, bold;  // 1/2048 em
};

constexpr Advance kAdvances[] = {
#include "render/text_metrics_table.inc"
};

// One code point from UTF-8 at `i`, advancing `i`; a stray byte counts as one character.
char32_t next_code_point(const std::string& s, std::size_t& i) {
    const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(s[k]); };
    const unsigned char b = byte(i);
    const int extra = b < 0x80 ? 0 : (b >> 5) == 0x6 ? 1 : (b >> 4) == 0xE ? 2 : (b >> 3) == 0x1E ? 3 : -1;
    if (extra == 0) return ++i, b;
    if (extra < 0 || i + static_cast<std::size_t>(extra) >= s.size()) return ++i, U'\uFFFD';
    char32_t c = b & (0x3F >> extra);
    for (int k = 1; k <= extra; ++k) c = (c << 6) | (byte(i + static_cast<std::size_t>(k)) & 0x3F);
    i += static_cast<std::size_t>(extra) + 1;
    return c;
}

double advance_em(char32_t c, bool bold) {
    const auto* end = std::end(kAdvances);
    const auto* it = std::find_if(std::begin(kAdvances), end, [c](const Advance& a) { return a.code == c; });
    if (it == end) return bold ? 1.1 : 1.0;
    return (bold ? it->bold : it->regular) / 2048.0;
}

}  // namespace

double text_width(const std::string& text, double size, bool bold) {
    double em = 0;
    for (std::size_t i = 0; i < text.size();) em += advance_em(next_code_point(text, i), bold);
    return em * size;
}

std::vector<std::string> wrap(const std::string& text, double width, double size, bool bold) {
    std::vector<std::string> lines{std::string()};
    const auto fits = [&](const std::string& s) { return text_width(s, size, bold) <= width; };
    std::size_t start = 0;
    while (start <= text.size()) {
        std::size_t space = text.find(' ', start);
        if (space == std::string::npos) space = text.size();
        const std::string word = text.substr(start, space - start);
        start = space + 1;
        std::string joined = lines.back().empty() ? word : lines.back() + " " + word;
        if (fits(joined)) {
            lines.back() = std::move(joined);
            continue;
        }
        if (!lines.back().empty()) lines.emplace_back();
        // A word too wide for a line of its own ("(x=1,y=1,…)"): broken after its
        // commas, and a piece still too wide between characters.
        for (std::size_t i = 0; i < word.size();) {
            const std::size_t comma = word.find(',', i);
            const std::size_t end = comma == std::string::npos ? word.size() : comma + 1;
            const std::string piece = word.substr(i, end - i);
            i = end;
            if (fits(lines.back() + piece)) {
                lines.back() += piece;
                continue;
            }
            if (!lines.back().empty()) lines.emplace_back();
            for (std::size_t k = 0; k < piece.size();) {
                std::size_t next = k;
                next_code_point(piece, next);
                const std::string character = piece.substr(k, next - k);
                if (!lines.back().empty() && !fits(lines.back() + character)) lines.emplace_back();
                lines.back() += character;
                k = next;
            }
        }
    }
    return lines;
}

}  // namespace rrcf::picture
