// Picture text: widths from DejaVu Sans's advances, and wrapping that never
// passes its width and never loses a character.
#include <catch2/catch.hpp>

#include <algorithm>

#include "render/text_metrics.hpp"

using rrcf::picture::text_width;
using rrcf::picture::wrap;

TEST_CASE("text widths are DejaVu Sans's advances", "[render]") {
    CHECK(text_width("a", 12) == Approx(1255.0 / 2048 * 12));
    CHECK(text_width("a", 12, true) > text_width("a", 12));
    CHECK(text_width("ab", 10) == Approx(text_width("a", 10) + text_width("b", 10)));
    CHECK(text_width("→", 12) == Approx(1716.0 / 2048 * 12));  // in the table
    CHECK(text_width("\xE4\xB8\xAD", 12) == Approx(12));       // not in it: a full em
    CHECK(text_width("\xE4", 12) == Approx(12));               // a stray byte is one character
    CHECK(text_width("", 12) == 0);
}

namespace {
std::string without_breaks(const std::vector<std::string>& lines) {
    std::string all;
    for (const std::string& l : lines) all += l;
    return all;
}
std::string without_spaces(std::string s) {
    s.erase(std::remove(s.begin(), s.end(), ' '), s.end());
    return s;
}
}  // namespace

TEST_CASE("wrapped lines fit their width and keep every character", "[render]") {
    const std::string texts[] = {
        "forward at (x=1,y=1,dir=right,o1_type=key,o1_colour=red,o1_x=3,o1_y=1,o2_type=ball) — region 77 states, ρ=1",
        "weather=sun, heading=N",
        "averyveryverylongwordwithoutanybreakopportunityatall",
        "a b  c",
        "",
        "→⇒ρ…"};
    for (const std::string& text : texts)
        for (double width : {30.0, 60.0, 104.0, 300.0, 2000.0}) {
            const auto lines = wrap(text, width, 12);
            REQUIRE(!lines.empty());
            for (const std::string& line : lines) {
                // A single character wider than the line is the only excuse.
                if (line.size() > 4) CHECK(text_width(line, 12) <= width);
            }
            CHECK(without_spaces(without_breaks(lines)) == without_spaces(text));
        }
    CHECK(wrap("weather=sun, heading=N", 104, 12) == std::vector<std::string>{"weather=sun,", "heading=N"});
    CHECK(wrap("(x=1,y=1,dir=right)", 80, 12) == std::vector<std::string>{"(x=1,y=1,", "dir=right)"});  // after a comma
}
