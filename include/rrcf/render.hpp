#pragma once
// Pictures of an explanation, drawn as the thesis draws them: one panel of the
// grid per value of the facet factors, cells coloured by action, the seed
// marked. SVG (byte-stable), or HTML with the SVG, a summary and a table.
#include <optional>
#include <string>
#include <vector>

#include "rrcf/space.hpp"

namespace rrcf {

struct Spec;

struct Wall {  // a segment along cell edges, in cell units (0..columns, 0..rows)
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};
struct Landmark {
    int column = 0, row = 0;
    std::string label;
};

// The spec's `render:` block.
struct RenderLayout {
    std::size_t grid_x = 0, grid_y = 1;  // factors giving the cell's column and row
    bool origin_bottom = false;          // row 0 drawn at the bottom
    std::optional<std::size_t> facet_rows, facet_cols;  // one panel per value
    std::vector<Wall> walls;
    std::vector<Landmark> landmarks;
    bool outline = true;                 // a frame around each panel
};

// Without a render block: the first two factors make the grid, the next two the facets.
RenderLayout default_layout(const Space& space);

enum class RenderShow { region, counterfactuals, both };

struct RenderOptions {
    RenderShow show = RenderShow::both;
    std::vector<ActionId> policy;  // when not empty: every state's action, drawn lightly underneath
};

// The spec a report was made with, rebuilt from the report itself (no render block).
Spec spec_from_report(const std::string& report_json, const std::string& source);

// Throws rrcf::Error naming `source` when the report does not list what is drawn.
std::string render_svg(const Spec& spec, const std::string& report_json, const RenderOptions& options,
                       const std::string& source);
std::string render_html(const Spec& spec, const std::string& report_json, const RenderOptions& options,
                        const std::string& source);

}  // namespace rrcf
