#include "rrcf/spec.hpp"

#include <set>
#include <stdexcept>

#include "file_util.hpp"
#include "identifier.hpp"
#include "observation_yaml.hpp"
#include "rrcf/state.hpp"
#include "yaml_util.hpp"

namespace rrcf {

namespace {


std::vector<std::string> read_labels(const yaml::Reader& r, const YAML::Node& node, const std::string& what) {
    r.require_sequence(node, what);
    if (node.size() == 0) r.fail(node, what + " is empty", "a domain needs at least one value");
    std::vector<std::string> labels;
    std::set<std::string> seen;
    for (const YAML::Node& v : node) {
        std::string label = r.string(v, "each of " + what);
        if (!seen.insert(label).second) r.fail(v, "duplicate value '" + label + "' in " + what);
        labels.push_back(std::move(label));
    }
    return labels;
}

Factor read_factor(const yaml::Reader& r, const YAML::Node& node, std::size_t index) {
    const std::string where = "factor #" + std::to_string(index + 1);
    r.require_map(node, where);
    if (!node["name"]) r.fail(node, where + " has no 'name'");
    Factor f;
    f.name = r.string(node["name"], where + " name");
    if (!is_identifier(f.name))
        r.fail(node["name"], "factor name '" + f.name + "' is not an identifier",
               "use letters, digits and _, starting with a letter");
    const std::string what = "factor '" + f.name + "'";
    if (!node["kind"]) r.fail(node, what + " has no 'kind'", "numeric, categorical or cyclic");
    const std::string kind = r.string(node["kind"], what + " kind");

    if (kind == "numeric") {
        r.only_keys(node, {"name", "kind", "range", "weight", "frozen", "description"}, what);
        const YAML::Node range = node["range"];
        if (!range) r.fail(node, what + " has no 'range'", "numeric factors need range: [lo, hi]");
        if (!range.IsSequence() || range.size() != 2)
            r.fail(range, what + " range must be [lo, hi]");
        const std::int64_t lo = r.integer(range[0], what + " range lo");
        const std::int64_t hi = r.integer(range[1], what + " range hi");
        if (hi < lo) r.fail(range, what + " range [" + std::to_string(lo) + ", " + std::to_string(hi) +
                                       "] is empty or reversed", "write [lo, hi] with lo <= hi");
        f.kind = FactorKind::numeric;
        f.lo = lo;
        f.size = static_cast<std::uint64_t>(hi) - static_cast<std::uint64_t>(lo) + 1;  // no signed overflow
        if (f.size == 0) r.fail(range, what + " range is too large");
    } else if (kind == "categorical" || kind == "symbolic" || kind == "cyclic") {
        f.kind = kind == "cyclic" ? FactorKind::cyclic : FactorKind::categorical;
        r.only_keys(node, {"name", "kind", "values", "labels", "size", "weight", "frozen", "description"}, what);
        if (node["values"] && node["labels"])
            r.fail(node["labels"], what + " has both 'values' and 'labels'", "they mean the same; keep one");
        const YAML::Node labels = node["values"] ? node["values"] : node["labels"];
        if (labels) f.labels = read_labels(r, labels, what + " values");
        if (node["size"]) {
            f.size = r.positive(node["size"], what + " size");
            if (!f.labels.empty() && f.labels.size() != f.size)
                r.fail(node["size"], what + " size " + std::to_string(f.size) + " differs from its " +
                                         std::to_string(f.labels.size()) + " values");
        } else if (!f.labels.empty()) {
            f.size = f.labels.size();
        } else {
            r.fail(node, what + " needs 'values' or 'size'");
        }
    } else {
        r.fail(node["kind"], "unknown kind '" + kind + "' for " + what,
               "numeric, categorical (or symbolic) or cyclic");
    }
    if (node["weight"]) {
        f.weight = r.positive(node["weight"], what + " weight");
        if (f.weight > (1u << 20)) r.fail(node["weight"], what + " weight is too large", "at most 1048576");
    }
    if (node["frozen"]) f.frozen = r.boolean(node["frozen"], what + " frozen");
    return f;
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
                    if (k == j) r.fail(n, "factor '" + name + "' is used twice in render", "each factor in one place only");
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
        const int cols = static_cast<int>(space.factors[l.grid_x].size), rows = static_cast<int>(space.factors[l.grid_y].size);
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
                if (!m["at"] || !m["at"].IsSequence() || m["at"].size() != 2) r.fail(m, "a landmark needs at: [column, row]");
                Landmark mark{static_cast<int>(r.integer(m["at"][0], "landmark column")),
                              static_cast<int>(r.integer(m["at"][1], "landmark row")), r.string(m["label"], "landmark label")};
                if (mark.column < 0 || mark.column >= cols || mark.row < 0 || mark.row >= rows)
                    r.fail(m, "landmark outside the grid");
                l.landmarks.push_back(mark);
            }
        }
        if (o["outline"]) l.outline = r.boolean(o["outline"], "render overlay outline");
    }
    return l;
}

// `constraints:` (expressions, checked here) and `forbid:` (partial assignments).
Validity read_validity(const yaml::Reader& r, const YAML::Node& root, const Space& space) {
    Validity v;
    if (const YAML::Node list = root["constraints"]) {
        r.require_sequence(list, "constraints");
        for (const YAML::Node& c : list) {
            if (!c.Tag().empty() && c.Tag() != "?" && c.Tag() != "!")
                r.fail(c, "a constraint starting with '!' reads as a YAML tag (" + c.Tag() + ")", "quote it: - \"!(x == 1)\"");
            v.constraints.push_back({r.string(c, "each constraint"), yaml::line_of(c)});
        }
        check_constraints(space, v, r.source);
    }
    if (const YAML::Node list = root["forbid"]) {
        r.require_sequence(list, "forbid");
        for (const YAML::Node& item : list) {
            r.require_map(item, "each forbid entry");
            if (item.size() == 0) r.fail(item, "an empty forbid entry would forbid every state", "e.g. {x: 2, y: 1}");
            ForbiddenAssignment f;
            f.line = yaml::line_of(item);
            for (const auto& kv : item) {
                const std::string name = r.string(kv.first, "a forbid factor");
                std::size_t j = 0;
                while (j < space.factors.size() && space.factors[j].name != name) ++j;
                if (j == space.factors.size()) r.fail(kv.first, "unknown factor '" + name + "' in forbid");
                const std::string value = r.string(kv.second, "forbid value of '" + name + "'");
                f.positions.emplace_back(j, parse_value(space.factors[j], value, r.source, yaml::line_of(kv.second)));
                f.text += (f.text.empty() ? "{" : ", ") + name + ": " + value;
            }
            f.text += "}";
            v.forbid.push_back(std::move(f));
        }
    }
    return v;
}

}  // namespace

Spec parse_spec(const std::string& text, const std::string& source) {
    const yaml::Reader r{source};
    const YAML::Node root = yaml::parse(text, source);
    if (!root || root.IsNull()) throw Error(source, "the spec is empty", "see README: Spec format");
    r.require_map(root, "the spec");
    r.only_keys(root, {"name", "description", "factors", "actions", "distance", "constraints", "forbid", "observation", "render"},
                "the spec");

    Spec spec;
    spec.path = source;
    if (!root["name"]) r.fail(root, "the spec has no 'name'");
    spec.name = r.string(root["name"], "name");

    const YAML::Node factors = root["factors"];
    if (!factors) r.fail(root, "the spec has no 'factors'");
    r.require_sequence(factors, "factors");
    if (factors.size() == 0) r.fail(factors, "factors is empty", "declare at least one factor");
    std::vector<Factor> list;
    std::set<std::string> names;
    for (std::size_t i = 0; i < factors.size(); ++i) {
        list.push_back(read_factor(r, factors[i], i));
        if (!names.insert(list.back().name).second)
            r.fail(factors[i]["name"], "duplicate factor name '" + list.back().name + "'");
    }

    const YAML::Node actions = root["actions"];
    if (!actions) r.fail(root, "the spec has no 'actions'");
    r.require_sequence(actions, "actions");
    if (actions.size() == 0) r.fail(actions, "actions is empty", "declare at least one action");
    std::set<std::string> seen;
    for (const YAML::Node& a : actions) {
        std::string label = r.string(a, "each action");
        if (!seen.insert(label).second) r.fail(a, "duplicate action '" + label + "'");
        spec.actions.push_back(std::move(label));
    }

    Metric metric = Metric::hybrid;
    if (root["distance"]) {
        const std::string d = r.string(root["distance"], "distance");
        if (d == "hybrid") metric = Metric::hybrid;
        else if (d == "manhattan") metric = Metric::manhattan;
        else if (d == "hamming") metric = Metric::hamming;
        else r.fail(root["distance"], "unknown distance '" + d + "'", "hybrid, manhattan or hamming");
    }
    try {
        spec.space = make_space(std::move(list), metric);
    } catch (const std::invalid_argument& e) {
        r.fail(factors, e.what(), "use fewer or smaller factors");
    }
    if (root["constraints"] || root["forbid"]) spec.validity = read_validity(r, root, spec.space);
    if (root["observation"]) spec.observation = read_observation(r, root["observation"], spec.space, "observation");
    if (root["render"]) spec.render = read_render(r, root["render"], spec.space);
    return spec;
}

Spec load_spec(const std::string& path) {
    return parse_spec(files::read(path, "check the path given to --spec"), path);
}

ActionId action_id(const Spec& spec, std::string_view token, const std::string& source) {
    for (std::size_t a = 0; a < spec.actions.size(); ++a)
        if (spec.actions[a] == token) return static_cast<ActionId>(a);
    std::int64_t v = 0;
    if (yaml::parse_int(token, v) && v >= 0 && v < static_cast<std::int64_t>(spec.actions.size()))
        return static_cast<ActionId>(v);
    std::string list;
    for (const std::string& a : spec.actions) list += (list.empty() ? "" : ", ") + a;
    throw Error(source, "unknown action '" + std::string(token) + "'",
                "one of " + list + " or an index 0.." + std::to_string(spec.actions.size() - 1));
}

}  // namespace rrcf
