#pragma once
// How the states of a space map to a picture: the spec's `render:` block. Part
// of the spec; the render layer draws with it.
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "rrcf/names.hpp"
#include "rrcf/space.hpp"

namespace rrcf {

struct Wall {  // a segment along cell edges, in cell units (0..columns, 0..rows)
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};
struct Landmark {
    int column = 0, row = 0;
    std::string label;
};

// Which way an action's arrow points on the picture (rrcf render --arrows).
enum class Direction { none, up, down, left, right };
inline constexpr Named<Direction> kDirectionNames[] = {{Direction::none, "none"},
                                                       {Direction::up, "up"},
                                                       {Direction::down, "down"},
                                                       {Direction::left, "left"},
                                                       {Direction::right, "right"}};
constexpr NameTable<Direction> names_of(Direction) { return {"direction", kDirectionNames}; }

struct RenderLayout {
    std::size_t grid_x = 0, grid_y = 1;                 // factors giving the cell's column and row
    bool origin_bottom = false;                         // row 0 drawn at the bottom
    std::optional<std::size_t> facet_rows, facet_cols;  // one panel per value
    std::vector<Wall> walls;
    std::vector<Landmark> landmarks;
    bool outline = true;  // a frame around each panel
    // Per action, its arrow; empty when the block gives no `arrows:` (the
    // picture then infers them from the action names, see action_directions).
    std::vector<Direction> arrows;
};

// Without a render block: the first two factors make the grid, the next two the facets.
RenderLayout default_layout(const Space& space);

}  // namespace rrcf
