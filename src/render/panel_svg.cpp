#include "render/panel_svg.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>

#include "render/text_metrics.hpp"
#include "rrcf/error.hpp"
#include "rrcf/spec.hpp"

namespace rrcf::picture {

namespace {

constexpr int kMaxRowLabel = 80;  // px; a longer row value is cut

std::string row_label(const Space& space, const Frame& frame, int dr) {
    const RenderLayout& L = frame.layout;
    return value_text(space.factors[L.grid_y], static_cast<std::uint64_t>(L.origin_bottom ? frame.rows - 1 - dr : dr));
}

// `text` cut (at a character boundary) to at most `room` px.
std::string fitted(std::string text, double room) {
    while (!text.empty() && text_width(text, kTickSize) > room) {
        text.pop_back();
        while (!text.empty() && (static_cast<unsigned char>(text.back()) & 0xC0) == 0x80) text.pop_back();
    }
    return text;
}

// The compass words and where they point; see action_directions.
struct Compass {
    const char* word;
    Direction direction;
};
constexpr Compass kCompass[] = {{"up", Direction::up},       {"north", Direction::up},   {"down", Direction::down},
                                {"south", Direction::down},  {"left", Direction::left},  {"west", Direction::left},
                                {"right", Direction::right}, {"east", Direction::right}};

Direction compass(std::string name) {
    std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) { return std::tolower(c); });
    for (const char* prefix : {"move_", "move ", "move-", "go_"})
        if (name.rfind(prefix, 0) == 0) name = name.substr(std::string(prefix).size());
    for (const Compass& c : kCompass)
        if (name == c.word) return c.direction;
    return Direction::none;
}

}  // namespace

TickRoom tick_room(const Space& space, const Frame& frame, int cell) {
    TickRoom room;
    room.top = kTickSize + 4;
    double widest = 0;
    for (int c = 0; c < frame.columns; ++c)
        widest = std::max(widest, text_width(value_text(space.factors[frame.layout.grid_x], c), kTickSize));
    room.every = std::max(1, static_cast<int>(std::ceil((widest + 4) / cell)));
    if (frame.layout.grid_y == frame.layout.grid_x) return room;  // one row: no row ticks
    double row_w = 0;
    for (int dr = 0; dr < frame.rows; ++dr) row_w = std::max(row_w, text_width(row_label(space, frame, dr), kTickSize));
    room.left = static_cast<int>(std::ceil(std::min<double>(row_w, kMaxRowLabel))) + 4;
    return room;
}

void draw_ticks(std::ostream& svg, const Space& space, const Frame& frame, const TickRoom& room, int cell, int px,
                int py) {
    const Factor& columns = space.factors[frame.layout.grid_x];
    for (int c = 0; c < frame.columns; c += room.every)
        svg << "<text class=\"tick\" x=\"" << px + c * cell + cell / 2 << "\" y=\"" << py - 3
            << "\" text-anchor=\"middle\" font-size=\"" << kTickSize << "\" fill=\"#555555\">"
            << escape(value_text(columns, static_cast<std::uint64_t>(c))) << "</text>\n";
    if (!room.left) return;
    for (int dr = 0; dr < frame.rows; ++dr)
        svg << "<text class=\"tick\" x=\"" << px - 3 << "\" y=\"" << py + dr * cell + cell / 2 + 3
            << "\" text-anchor=\"end\" font-size=\"" << kTickSize << "\" fill=\"#555555\">"
            << escape(fitted(row_label(space, frame, dr), kMaxRowLabel)) << "</text>\n";
}

void draw_overlay(std::ostream& svg, const Frame& frame, int cell, int px, int py, int frame_width) {
    const RenderLayout& L = frame.layout;
    for (const Landmark& m : L.landmarks) {  // smaller until it fits, else cut
        const double room = cell - 4;
        double size = 8;
        while (size > 6 && text_width(m.label, size) > room) size -= 0.5;
        std::string shown = m.label;
        while (!shown.empty() && text_width(shown, size) > room) shown.pop_back();
        while (!shown.empty() && (static_cast<unsigned char>(shown.back()) & 0xC0) == 0x80) shown.pop_back();
        const int row = L.origin_bottom ? frame.rows - 1 - m.row : m.row;
        svg << "<text class=\"landmark\" x=\"" << px + m.column * cell + 2 << "\" y=\"" << py + row * cell + 8
            << "\" font-size=\"" << size << "\" fill=\"#333333\">" << escape(shown) << "</text>\n";
    }
    for (const Wall& w : L.walls) {
        auto ypix = [&](int edge) { return py + (L.origin_bottom ? frame.rows - edge : edge) * cell; };
        svg << "<line class=\"wall\" x1=\"" << px + w.x0 * cell << "\" y1=\"" << ypix(w.y0) << "\" x2=\""
            << px + w.x1 * cell << "\" y2=\"" << ypix(w.y1) << "\" stroke=\"#000000\" stroke-width=\"4\"/>\n";
    }
    if (L.outline)
        svg << "<rect class=\"frame\" x=\"" << px << "\" y=\"" << py << "\" width=\"" << frame.columns * cell
            << "\" height=\"" << frame.rows * cell << "\" fill=\"none\" stroke=\"#000000\" stroke-width=\""
            << frame_width << "\"/>\n";
}

std::vector<Direction> action_directions(const Spec& spec, const std::string& flag) {
    std::vector<Direction> out;
    if (spec.render && !spec.render->arrows.empty()) {
        out = spec.render->arrows;
    } else {
        bool vertical = false, horizontal = false;
        for (const std::string& a : spec.actions) {
            const Direction d = compass(a);
            vertical |= d == Direction::up || d == Direction::down;
            horizontal |= d == Direction::left || d == Direction::right;
            out.push_back(d);
        }
        if (!vertical || !horizontal) out.assign(spec.actions.size(), Direction::none);
    }
    if (std::all_of(out.begin(), out.end(), [](Direction d) { return d == Direction::none; }))
        throw Error(flag, "cannot tell which way the spec's actions point",
                    "give the spec's render block arrows: {ACTION: up|down|left|right|none}");
    return out;
}

void draw_arrow(std::ostream& svg, Direction d, int x, int y, int cell) {
    int angle = 0;  // the shape points right; rotated about the cell's centre
    switch (d) {
        case Direction::none: return;
        case Direction::right: angle = 0; break;
        case Direction::down: angle = 90; break;
        case Direction::left: angle = 180; break;
        case Direction::up: angle = 270; break;
    }
    const int cx = x + cell / 2, cy = y + cell / 2;
    svg << "<path class=\"arrow\" d=\"M" << cx - 7 << " " << cy - 1.5 << " L" << cx + 1 << " " << cy - 1.5 << " L"
        << cx + 1 << " " << cy - 5 << " L" << cx + 7 << " " << cy << " L" << cx + 1 << " " << cy + 5 << " L" << cx + 1
        << " " << cy + 1.5 << " L" << cx - 7 << " " << cy + 1.5 << " Z\"";
    if (angle) svg << " transform=\"rotate(" << angle << " " << cx << " " << cy << ")\"";
    svg << " fill=\"#222222\" stroke=\"#FFFFFF\" stroke-width=\"0.75\"/>\n";
}

const char* arrow_glyph(Direction d) {
    switch (d) {
        case Direction::none: return "";
        case Direction::up: return "↑";
        case Direction::down: return "↓";
        case Direction::left: return "←";
        case Direction::right: return "→";
    }
    return "";
}

}  // namespace rrcf::picture

namespace rrcf {
void check_arrows(const Spec& spec, const std::string& flag) { picture::action_directions(spec, flag); }
}  // namespace rrcf
