// The spec's `render:` block, read and checked against the space.
#include "rrcf/render_layout.hpp"

#include <algorithm>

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

namespace {

// The `render:` block: which factors make the grid and the facets, and a static overlay.
class LayoutReader {
public:
    LayoutReader(const yaml::Reader& r, const Space& space, const std::vector<std::string>& actions)
        : r_(r), space_(space), actions_(actions) {}

    RenderLayout read(const YAML::Node& node) {
        r_.require_map(node, "render");
        r_.only_keys(node, {"grid", "facets", "overlay", "arrows"}, "render");
        read_grid(node);
        if (const YAML::Node f = node["facets"]) read_facets(f);
        if (const YAML::Node o = node["overlay"]) read_overlay(o);
        if (const YAML::Node a = node["arrows"]) read_arrows(a);
        return l_;
    }

private:
    // A factor by name, each used in one place only.
    std::size_t factor(const YAML::Node& n, const std::string& what) {
        const std::string name = r_.string(n, what);
        for (std::size_t j = 0; j < space_.factors.size(); ++j)
            if (space_.factors[j].name == name) {
                for (std::size_t k : used_)
                    if (k == j)
                        r_.fail(n, "factor '" + name + "' is used twice in render", "each factor in one place only");
                used_.push_back(j);
                return j;
            }
        std::vector<std::string> names;
        std::string list;
        for (const Factor& f : space_.factors) {
            names.push_back(f.name);
            list += (list.empty() ? "" : ", ") + f.name;
        }
        r_.fail(n, "unknown factor '" + name + "' in " + what, did_you_mean(name, names) + "factors: " + list);
    }

    // An integer in [0, limit].
    int coordinate(const YAML::Node& n, const std::string& what, int limit) const {
        const std::int64_t v = r_.integer(n, what);
        if (v < 0 || v > limit) r_.fail(n, what + " outside 0.." + std::to_string(limit));
        return static_cast<int>(v);
    }

    void read_grid(const YAML::Node& node) {
        const YAML::Node grid = node["grid"];
        if (!grid) r_.fail(node, "render has no 'grid'", "grid: {x: <factor>, y: <factor>}");
        r_.require_map(grid, "render grid");
        r_.only_keys(grid, {"x", "y", "origin"}, "render grid");
        if (!grid["x"] || !grid["y"]) r_.fail(grid, "render grid needs x and y", "grid: {x: <factor>, y: <factor>}");
        l_.grid_x = factor(grid["x"], "render grid x");
        l_.grid_y = factor(grid["y"], "render grid y");
        if (grid["origin"]) {
            const std::string o = r_.string(grid["origin"], "render grid origin");
            if (o != "top-left" && o != "bottom-left")
                r_.fail(grid["origin"], "unknown origin '" + o + "'", "top-left or bottom-left");
            l_.origin_bottom = o == "bottom-left";
        }
        columns_ = static_cast<int>(std::min<std::uint64_t>(space_.factors[l_.grid_x].size, INT32_MAX));
        rows_ = static_cast<int>(std::min<std::uint64_t>(space_.factors[l_.grid_y].size, INT32_MAX));
    }

    void read_facets(const YAML::Node& f) {
        r_.require_map(f, "render facets");
        r_.only_keys(f, {"rows", "cols"}, "render facets");
        if (f["rows"]) l_.facet_rows = factor(f["rows"], "render facets rows");
        if (f["cols"]) l_.facet_cols = factor(f["cols"], "render facets cols");
    }

    void read_overlay(const YAML::Node& o) {
        r_.require_map(o, "render overlay");
        r_.only_keys(o, {"walls", "landmarks", "outline"}, "render overlay");
        if (const YAML::Node walls = o["walls"]) {
            r_.require_sequence(walls, "render overlay walls");
            for (const YAML::Node& w : walls) l_.walls.push_back(wall(w));
        }
        if (const YAML::Node marks = o["landmarks"]) {
            r_.require_sequence(marks, "render overlay landmarks");
            for (const YAML::Node& m : marks) l_.landmarks.push_back(landmark(m));
        }
        if (o["outline"]) l_.outline = r_.boolean(o["outline"], "render overlay outline");
    }

    // arrows: {ACTION: up|down|left|right|none}; an action left out has none.
    void read_arrows(const YAML::Node& a) {
        r_.require_map(a, "render arrows");
        l_.arrows.assign(actions_.size(), Direction::none);
        for (const auto& entry : a) {
            const std::string name = r_.string(entry.first, "an action in render arrows");
            const auto at = std::find(actions_.begin(), actions_.end(), name);
            if (at == actions_.end())
                r_.fail(entry.first, "'" + name + "' is not an action of the spec",
                        did_you_mean(name, actions_) + "render arrows: {ACTION: up|down|left|right|none}");
            l_.arrows[static_cast<std::size_t>(at - actions_.begin())] =
                r_.named<Direction>(entry.second, "render arrows " + name);
        }
    }

    Wall wall(const YAML::Node& w) const {
        if (!w.IsSequence() || w.size() != 4) r_.fail(w, "a wall is [x0, y0, x1, y1] in cell edges");
        return {coordinate(w[0], "wall x", columns_), coordinate(w[1], "wall y", rows_),
                coordinate(w[2], "wall x", columns_), coordinate(w[3], "wall y", rows_)};
    }

    Landmark landmark(const YAML::Node& m) const {
        r_.require_map(m, "a landmark");
        r_.only_keys(m, {"at", "label"}, "a landmark");
        if (!m["at"] || !m["at"].IsSequence() || m["at"].size() != 2) r_.fail(m, "a landmark needs at: [column, row]");
        const std::int64_t column = r_.integer(m["at"][0], "landmark column"),
                           row = r_.integer(m["at"][1], "landmark row");
        if (column < 0 || column >= columns_ || row < 0 || row >= rows_) r_.fail(m, "landmark outside the grid");
        return {static_cast<int>(column), static_cast<int>(row), r_.string(m["label"], "landmark label")};
    }

    const yaml::Reader& r_;
    const Space& space_;
    const std::vector<std::string>& actions_;
    RenderLayout l_;
    std::vector<std::size_t> used_;
    int columns_ = 0, rows_ = 0;
};

}  // namespace

RenderLayout read_render(const yaml::Reader& r, const YAML::Node& node, const Space& space,
                         const std::vector<std::string>& actions) {
    return LayoutReader(r, space, actions).read(node);
}

}  // namespace rrcf
