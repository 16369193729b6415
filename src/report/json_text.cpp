#include "report/json_text.hpp"

namespace rrcf::report_json {

Json value_json(const Factor& f, std::uint64_t p) {
    if (!f.labels.empty()) return f.labels[p];
    if (f.kind == FactorKind::numeric) return f.lo + static_cast<std::int64_t>(p);
    return p;
}

Json state_json(const Space& space, StateIndex s) {
    Json a = Json::array();
    for (std::size_t j = 0; j < space.factors.size(); ++j)
        a.push_back(value_json(space.factors[j], position(space, s, j)));
    return a;
}

namespace {

// The spec's render block, in the shape of its YAML, so that a report drawn
// without --spec is drawn as the spec draws it.
Json render_json(const Spec& spec) {
    const RenderLayout& L = *spec.render;
    const auto name = [&](std::size_t j) { return spec.space.factors[j].name; };
    Json r;
    r["grid"] = {
        {"x", name(L.grid_x)}, {"y", name(L.grid_y)}, {"origin", L.origin_bottom ? "bottom-left" : "top-left"}};
    Json facets = Json::object();
    if (L.facet_rows) facets["rows"] = name(*L.facet_rows);
    if (L.facet_cols) facets["cols"] = name(*L.facet_cols);
    if (!facets.empty()) r["facets"] = facets;
    Json walls = Json::array(), landmarks = Json::array();
    for (const Wall& w : L.walls) walls.push_back({w.x0, w.y0, w.x1, w.y1});
    for (const Landmark& m : L.landmarks) landmarks.push_back({{"at", {m.column, m.row}}, {"label", m.label}});
    r["overlay"] = {{"walls", walls}, {"landmarks", landmarks}, {"outline", L.outline}};
    if (!L.arrows.empty()) {
        Json arrows = Json::object();
        for (std::size_t a = 0; a < L.arrows.size(); ++a) arrows[spec.actions[a]] = to_string(L.arrows[a]);
        r["arrows"] = arrows;
    }
    return r;
}

}  // namespace

Json policy_json(const PolicyFile& file, const std::vector<PolicySetting>& settings) {
    Json policy = {{"path", file.path}, {"format", file.format}, {"sha256", file.sha256}};
    for (const PolicySetting& s : settings)
        policy["settings"].push_back({{"key", s.key}, {"value", s.value}, {"from", to_string(s.source)}});
    return policy;
}

Json spec_json(const Spec& spec) {
    Json factors = Json::array();
    for (const Factor& f : spec.space.factors) {
        Json j;
        j["name"] = f.name;
        j["kind"] = to_string(f.kind);
        if (f.kind == FactorKind::numeric)
            j["range"] = {f.lo, f.lo + static_cast<std::int64_t>(f.size - 1)};
        else if (!f.labels.empty())
            j["values"] = f.labels;
        else
            j["size"] = f.size;
        j["weight"] = f.weight;
        j["frozen"] = f.frozen;
        factors.push_back(j);
    }
    Json j;
    j["name"] = spec.name;
    j["factors"] = factors;
    j["actions"] = spec.actions;
    j["distance"] = to_string(spec.space.metric);
    j["states"] = spec.space.size;
    if (!spec.validity.constraints.empty()) {
        Json list = Json::array();
        for (const Constraint& c : spec.validity.constraints) list.push_back(c.expression);
        j["constraints"] = list;
    }
    if (!spec.validity.forbid.empty()) {
        Json list = Json::array();
        for (const ForbiddenAssignment& f : spec.validity.forbid) {
            Json one = Json::object();
            for (const auto& [k, p] : f.positions)
                one[spec.space.factors[k].name] = value_json(spec.space.factors[k], p);
            list.push_back(one);
        }
        j["forbid"] = list;
    }
    if (spec.render) j["render"] = render_json(spec);
    return j;
}

std::string compact(const Json& j) {
    if (j.is_object()) {
        std::string s = "{";
        for (const auto& [key, value] : j.items())
            s += (s.size() > 1 ? ", " : "") + Json(key).dump() + ": " + compact(value);
        return s + "}";
    }
    if (j.is_array()) {
        std::string s = "[";
        for (const Json& v : j) s += (s.size() > 1 ? "," : "") + compact(v);
        return s + "]";
    }
    return j.dump();
}

void emit(std::string& out, const Json& j, int indent) {
    const std::string pad(static_cast<std::size_t>(indent) * 2, ' ');
    const std::string inner(static_cast<std::size_t>(indent + 1) * 2, ' ');
    if (j.is_object()) {
        if (j.empty()) {
            out += "{}";
            return;
        }
        out += "{\n";
        bool first = true;
        for (const auto& [key, value] : j.items()) {
            if (!first) out += ",\n";
            first = false;
            out += inner + Json(key).dump() + ": ";
            emit(out, value, indent + 1);
        }
        out += "\n" + pad + "}";
    } else if (j.is_array()) {
        bool scalars = true;
        for (const Json& v : j) scalars = scalars && v.is_primitive();
        if (j.empty() || scalars) {
            out += j.dump();
            return;
        }
        out += "[\n";
        for (std::size_t i = 0; i < j.size(); ++i) out += inner + compact(j[i]) + (i + 1 < j.size() ? ",\n" : "\n");
        out += pad + "]";
    } else {
        out += j.dump();
    }
}

}  // namespace rrcf::report_json
