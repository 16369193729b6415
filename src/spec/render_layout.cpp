// The spec's `render:` block, read and checked against the space.
#include "rrcf/render_layout.hpp"

#include "spec/render_layout_yaml.hpp"

namespace rrcf {

RenderLayout default_layout(const Space& space) {
    RenderLayout l;
    const std::size_t k = space.factors.size();
    l.grid_x = 0;
    l.grid_y = k > 1 ? 1 : 0;
    if (k > 2) l.facet_rows = 2;
    if (k > 3) l.facet_cols = 3;
    return l;
}

// The `render:` block: which factors make the grid and the facets, and a static overlay.
RenderLayout read_render(const yaml::Reader& r, const YAML::Node& node, const Space& space) {
    r.require_map(node, "render");
    r.only_keys(node, {"grid", "facets", "overlay"}, "render");
    std::vector<std::pair<std::size_t, YAML::Node>> used;
    auto factor = [&](const YAML::Node& n, const std::string& what) {
        const std::string name = r.string(n, what);
        for (std::size_t j = 0; j < space.factors.size(); ++j)
            if (space.factors[j].name == name) {
                for (const auto& [k, at] : used)
                    if (k == j)
                        r.fail(n, "factor '" + name + "' is used twice in render", "each factor in one place only");
                used.emplace_back(j, n);
                return j;
            }
        std::string names;
        for (const Factor& f : space.factors) names += (names.empty() ? "" : ", ") + f.name;
        r.fail(n, "unknown factor '" + name + "' in " + what, "factors: " + names);
    };
    RenderLayout l;
    const YAML::Node grid = node["grid"];
    if (!grid) r.fail(node, "render has no 'grid'", "grid: {x: <factor>, y: <factor>}");
    r.require_map(grid, "render grid");
    r.only_keys(grid, {"x", "y", "origin"}, "render grid");
    if (!grid["x"] || !grid["y"]) r.fail(grid, "render grid needs x and y", "grid: {x: <factor>, y: <factor>}");
    l.grid_x = factor(grid["x"], "render grid x");
    l.grid_y = factor(grid["y"], "render grid y");
    if (grid["origin"]) {
        const std::string o = r.string(grid["origin"], "render grid origin");
        if (o != "top-left" && o != "bottom-left")
            r.fail(grid["origin"], "unknown origin '" + o + "'", "top-left or bottom-left");
        l.origin_bottom = o == "bottom-left";
    }
    if (const YAML::Node f = node["facets"]) {
        r.require_map(f, "render facets");
        r.only_keys(f, {"rows", "cols"}, "render facets");
        if (f["rows"]) l.facet_rows = factor(f["rows"], "render facets rows");
        if (f["cols"]) l.facet_cols = factor(f["cols"], "render facets cols");
    }
    if (const YAML::Node o = node["overlay"]) {
        r.require_map(o, "render overlay");
        r.only_keys(o, {"walls", "landmarks", "outline"}, "render overlay");
        const int cols = static_cast<int>(space.factors[l.grid_x].size),
                  rows = static_cast<int>(space.factors[l.grid_y].size);
        if (const YAML::Node walls = o["walls"]) {
            r.require_sequence(walls, "render overlay walls");
            for (const YAML::Node& w : walls) {
                if (!w.IsSequence() || w.size() != 4) r.fail(w, "a wall is [x0, y0, x1, y1] in cell edges");
                Wall wall{static_cast<int>(r.integer(w[0], "wall x0")), static_cast<int>(r.integer(w[1], "wall y0")),
                          static_cast<int>(r.integer(w[2], "wall x1")), static_cast<int>(r.integer(w[3], "wall y1"))};
                for (int v : {wall.x0, wall.x1})
                    if (v < 0 || v > cols) r.fail(w, "wall x outside 0.." + std::to_string(cols));
                for (int v : {wall.y0, wall.y1})
                    if (v < 0 || v > rows) r.fail(w, "wall y outside 0.." + std::to_string(rows));
                l.walls.push_back(wall);
            }
        }
        if (const YAML::Node marks = o["landmarks"]) {
            r.require_sequence(marks, "render overlay landmarks");
            for (const YAML::Node& m : marks) {
                r.require_map(m, "a landmark");
                r.only_keys(m, {"at", "label"}, "a landmark");
                if (!m["at"] || !m["at"].IsSequence() || m["at"].size() != 2)
                    r.fail(m, "a landmark needs at: [column, row]");
                Landmark mark{static_cast<int>(r.integer(m["at"][0], "landmark column")),
                              static_cast<int>(r.integer(m["at"][1], "landmark row")),
                              r.string(m["label"], "landmark label")};
                if (mark.column < 0 || mark.column >= cols || mark.row < 0 || mark.row >= rows)
                    r.fail(m, "landmark outside the grid");
                l.landmarks.push_back(mark);
            }
        }
        if (o["outline"]) l.outline = r.boolean(o["outline"], "render overlay outline");
    }
    return l;
}

}  // namespace rrcf
