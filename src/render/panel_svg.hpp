#pragma once
// What every picture draws around and on a panel of the grid (private to
// src/render/): the axis ticks (each column's and row's factor value), the
// spec's overlay (landmarks, walls, frame), and an action's arrow. Shared by
// the explanation and the atlas pictures, so both read the same way.
#include <ostream>
#include <string>
#include <vector>

#include "render/picture.hpp"

namespace rrcf::picture {

inline constexpr int kTickSize = 9;  // px, the ticks' font

// The room the ticks take: a band above each panel and a column left of it.
struct TickRoom {
    int top = 0, left = 0;
    int every = 1;  // a column label on every n-th column, so that none overlap
};
TickRoom tick_room(const Space& space, const Frame& frame, int cell);

// The ticks of the panel whose top-left cell corner is (px, py).
void draw_ticks(std::ostream& svg, const Space& space, const Frame& frame, const TickRoom& room, int cell, int px,
                int py);

// The spec's overlay on the panel at (px, py): landmark labels (top-left of
// their cells), walls, and the frame of `frame_width` when the layout has one.
void draw_overlay(std::ostream& svg, const Frame& frame, int cell, int px, int py, int frame_width);

// The direction of each action's arrow: the render block's `arrows:`, else
// inferred from compass names (up/down/left/right, north/south/east/west, with
// an optional move_ prefix) when the actions hold a vertical and a horizontal
// one (left/right alone are turns, as in MiniGrid). Throws rrcf::Error(flag)
// when no action gets an arrow.
std::vector<Direction> action_directions(const Spec& spec, const std::string& flag);

// A dark arrow with a light rim, centred in the cell at (x, y); nothing for none.
void draw_arrow(std::ostream& svg, Direction d, int x, int y, int cell);

// "↓", "←", …: the arrow's glyph for legends; "" for none.
const char* arrow_glyph(Direction d);

}  // namespace rrcf::picture
