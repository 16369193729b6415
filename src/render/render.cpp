#include "rrcf/render.hpp"

#include <nlohmann/json.hpp>

#include <set>
#include <sstream>
#include <unordered_map>

#include "rrcf/error.hpp"
#include "rrcf/policy_file.hpp"
#include "rrcf/spec.hpp"

namespace rrcf {

namespace {

using Json = nlohmann::json;

// Okabe & Ito's colour-blind-safe palette, one colour per action.
const char* const kPalette[] = {"#E69F00", "#56B4E9", "#009E73", "#F0E442", "#0072B2", "#D55E00", "#CC79A7", "#000000"};
const char* colour(ActionId a) { return kPalette[static_cast<std::size_t>(a) % 8]; }

constexpr int kCell = 26, kGap = 22, kPanelTitle = 18, kMargin = 16, kTitle = 54, kLegend = 300, kLine = 18;

std::string escape(const std::string& s) {
    std::string out;
    for (char c : s) {
        switch (c) {
            case '&': out += "&amp;"; break;
            case '<': out += "&lt;"; break;
            case '>': out += "&gt;"; break;
            case '"': out += "&quot;"; break;
            default: out += c;
        }
    }
    return out;
}

std::uint64_t position_of(const Factor& f, const Json& v, const std::string& source) {
    if (v.is_string()) {
        for (std::size_t p = 0; p < f.labels.size(); ++p)
            if (f.labels[p] == v.get<std::string>()) return p;
    } else if (v.is_number_integer()) {
        const std::int64_t n = v.get<std::int64_t>();
        const std::int64_t lo = f.kind == FactorKind::numeric ? f.lo : 0;
        const std::uint64_t p = static_cast<std::uint64_t>(n) - static_cast<std::uint64_t>(lo);
        if (n >= lo && p < f.size) return p;
    }
    throw Error(source, "state value " + v.dump() + " is not in the domain of factor '" + f.name + "'",
                "render the report with the spec it was made with");
}

StateIndex index_of(const Space& space, const Json& state, const std::string& source) {
    if (!state.is_array() || state.size() != space.factors.size())
        throw Error(source, "a state of the report does not match the spec's factors",
                    "render with the report's own spec");
    Positions p(space.factors.size());
    for (std::size_t j = 0; j < p.size(); ++j) p[j] = position_of(space.factors[j], state[j], source);
    return state_index(space, p);
}

struct Counterfactual {
    StateIndex state;
    ActionId action;
    std::string changes;  // "x 0→1, P R→G"
};

// What a picture needs from a report.
struct Picture {
    StateIndex seed = 0;
    ActionId seed_action = 0;
    std::string title;
    std::set<StateIndex> region;
    std::vector<Counterfactual> minimal, boundary, targets;  // targets: the nearest states of each --target
    std::vector<std::string> target_lines;                   // "why not NORTH? d=2" per target
    std::string rho, status, mode, policy;
    std::uint64_t region_size = 0;
};

std::string change_list(const Json& changes) {
    std::string s;
    for (const Json& c : changes) {
        auto text = [](const Json& v) { return v.is_string() ? v.get<std::string>() : v.dump(); };
        s += (s.empty() ? "" : ", ") + c["factor"].get<std::string>() + " " + text(c["from"]) + "→" + text(c["to"]);
    }
    return s;
}

Picture read_picture(const Spec& spec, const std::string& text, const std::string& source, bool need_region) {
    Json r;
    try {
        r = Json::parse(text);
    } catch (const Json::exception&) {
        throw Error(source, "not a JSON report", "give a report written by rrcf explain or rrcf batch");
    }
    if (!r.is_object() || r.value("schema", "") != "rrcf.report/1")
        throw Error(source, "not an rrcf report (schema rrcf.report/1)",
                    "give a report written by rrcf explain or rrcf batch");
    Picture p;
    try {
        p.seed = index_of(spec.space, r["seed"]["state"], source);
        p.seed_action = r["seed"]["action"].get<ActionId>();
        p.mode = r["mode"].get<std::string>();
        p.policy = r["policy"]["path"].get<std::string>();
        p.status = r["counterfactuals"]["status"].get<std::string>();
        p.rho = r["counterfactuals"]["rho"].is_null() ? "unknown" : r["counterfactuals"]["rho"].dump();
        p.region_size = r["region"]["size"].get<std::uint64_t>();
        const Json& states = r["region"]["states"];
        if (states.is_null() && need_region)
            throw Error(source, "the report does not list its region", "explain again with --region-output list");
        if (!states.is_null())
            for (const Json& s : states) p.region.insert(index_of(spec.space, s, source));
        for (const char* list : {"minimal", "boundary"}) {
            const Json& cfs = r["counterfactuals"][list];
            if (cfs.is_null()) continue;
            for (const Json& c : cfs)
                (std::string(list) == "minimal" ? p.minimal : p.boundary)
                    .push_back({index_of(spec.space, c["state"], source), c["action"].get<ActionId>(),
                                change_list(c["changes"])});
        }
        if (r.contains("targets"))
            for (const Json& t : r["targets"]) {
                const std::string d =
                    t["distance"].is_null() ? t["status"].get<std::string>() : "d=" + t["distance"].dump();
                p.target_lines.push_back("why not " + t["action_label"].get<std::string>() + "? " + d);
                for (const Json& c : t["states"])
                    p.targets.push_back({index_of(spec.space, c["state"], source), c["action"].get<ActionId>(),
                                         change_list(c["changes"])});
            }
    } catch (const Json::exception&) {
        throw Error(source, "the report lacks a field rrcf render needs",
                    "give a report written by rrcf explain or rrcf batch");
    }
    for (ActionId a : {p.seed_action})
        if (a < 0 || static_cast<std::size_t>(a) >= spec.actions.size())
            throw Error(source, "the report's actions do not match the spec",
                        "render with the spec the report was made with");
    p.title = spec.actions[static_cast<std::size_t>(p.seed_action)] + " at " + state_text(spec.space, p.seed);
    return p;
}

const RenderLayout& layout_of(const Spec& spec, RenderLayout& fallback) {
    if (spec.render) return *spec.render;
    fallback = default_layout(spec.space);
    return fallback;
}

}  // namespace

Spec spec_from_report(const std::string& text, const std::string& source) {
    try {
        const Json r = Json::parse(text);
        const Json& s = r.at("spec");
        std::ostringstream yaml;
        yaml << "name: " << Json(s.at("name").get<std::string>()).dump() << "\nfactors:\n";
        for (const Json& f : s.at("factors")) {
            yaml << "  - {name: " << f.at("name").get<std::string>() << ", kind: " << f.at("kind").get<std::string>();
            if (f.contains("range")) yaml << ", range: " << f["range"].dump();
            if (f.contains("values")) yaml << ", values: " << f["values"].dump();
            if (f.contains("size")) yaml << ", size: " << f["size"].dump();
            yaml << ", weight: " << f.value("weight", 1)
                 << ", frozen: " << (f.value("frozen", false) ? "true" : "false") << "}\n";
        }
        yaml << "actions: " << s.at("actions").dump() << "\ndistance: " << s.at("distance").get<std::string>() << "\n";
        if (s.contains("constraints")) yaml << "constraints: " << s["constraints"].dump() << "\n";
        if (s.contains("forbid")) yaml << "forbid: " << s["forbid"].dump() << "\n";
        return parse_spec(yaml.str(), source);
    } catch (const Json::exception&) {
        throw Error(source, "not an rrcf report with a spec section",
                    "give a report written by rrcf explain or rrcf batch");
    }
}

std::string render_svg(const Spec& spec, const std::string& report_json, const RenderOptions& options,
                       const std::string& source) {
    const Space& space = spec.space;
    const bool show_region = options.show != RenderShow::counterfactuals;
    const bool show_cf = options.show != RenderShow::region;
    const Picture pic = read_picture(spec, report_json, source, show_region);
    RenderLayout fallback;
    const RenderLayout& L = layout_of(spec, fallback);
    if (!options.policy.empty() && options.policy.size() != space.size)
        throw Error(source, "the policy does not cover the spec's states", "give the policy the report was made with");

    const int columns = static_cast<int>(space.factors[L.grid_x].size);
    const int rows = L.grid_y == L.grid_x ? 1 : static_cast<int>(space.factors[L.grid_y].size);
    const int facet_rows = L.facet_rows ? static_cast<int>(space.factors[*L.facet_rows].size) : 1;
    const int facet_cols = L.facet_cols ? static_cast<int>(space.factors[*L.facet_cols].size) : 1;
    const int panel_w = columns * kCell, panel_h = rows * kCell;
    const int legend_x = kMargin + facet_cols * (panel_w + kGap);
    const Positions seed_pos = positions_of(space, pic.seed);

    std::unordered_map<StateIndex, const Counterfactual*> boundary, minimal, targets;
    for (const Counterfactual& c : pic.boundary) boundary[c.state] = &c;
    for (const Counterfactual& c : pic.minimal) minimal[c.state] = &c;
    for (const Counterfactual& c : pic.targets) targets[c.state] = &c;
    const auto validity = make_state_filter(space, spec.validity);

    // Legend lines: actions, then the minimal counterfactuals.
    std::vector<std::pair<std::string, std::string>> legend;  // (colour, text)
    for (std::size_t a = 0; a < spec.actions.size(); ++a)
        legend.emplace_back(colour(static_cast<ActionId>(a)), spec.actions[a]);
    std::vector<std::pair<std::string, std::string>> changes;
    for (std::size_t i = 0; i < pic.minimal.size() && i < 24; ++i)
        changes.emplace_back(
            colour(pic.minimal[i].action),
            pic.minimal[i].changes + " ⇒ " + spec.actions[static_cast<std::size_t>(pic.minimal[i].action)]);
    if (pic.minimal.size() > 24)
        changes.emplace_back("#FFFFFF", "… " + std::to_string(pic.minimal.size() - 24) + " more");
    std::vector<std::pair<std::string, std::string>> target_legend;
    for (const std::string& line : pic.target_lines) target_legend.emplace_back("", line);
    for (std::size_t i = 0; i < pic.targets.size() && i < 12; ++i)
        target_legend.emplace_back(
            colour(pic.targets[i].action),
            pic.targets[i].changes + " ⇒ " + spec.actions[static_cast<std::size_t>(pic.targets[i].action)]);
    const int legend_h =
        static_cast<int>(legend.size() + changes.size() + 4 + (target_legend.empty() ? 0 : target_legend.size() + 2)) *
        kLine;
    const int width = legend_x + kLegend;
    const int height = std::max(kTitle + facet_rows * (panel_h + kGap + kPanelTitle), kTitle + legend_h) + kMargin;

    std::ostringstream svg;
    svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
        << "\" viewBox=\"0 0 " << width << " " << height << "\" font-family=\"sans-serif\" font-size=\"12\">\n";
    svg << "<rect class=\"background\" x=\"0\" y=\"0\" width=\"" << width << "\" height=\"" << height
        << "\" fill=\"#FFFFFF\"/>\n";
    svg << "<text class=\"title\" x=\"" << kMargin << "\" y=\"22\" font-size=\"16\" font-weight=\"bold\">"
        << escape(pic.title) << " — region " << pic.region_size << " states, ρ=" << escape(pic.rho) << "</text>\n";
    std::string held;
    for (std::size_t j = 0; j < space.factors.size(); ++j)
        if (j != L.grid_x && j != L.grid_y && j != L.facet_rows.value_or(SIZE_MAX) &&
            j != L.facet_cols.value_or(SIZE_MAX))
            held +=
                (held.empty() ? "" : ", ") + space.factors[j].name + "=" + value_text(space.factors[j], seed_pos[j]);
    svg << "<text class=\"caption\" x=\"" << kMargin << "\" y=\"40\" fill=\"#444444\">" << escape(pic.mode)
        << " search, policy " << escape(pic.policy) << "; columns " << escape(space.factors[L.grid_x].name) << ", rows "
        << escape(space.factors[L.grid_y].name) << (held.empty() ? "" : "; held at the seed: " + escape(held))
        << "</text>\n";

    for (int fr = 0; fr < facet_rows; ++fr)
        for (int fc = 0; fc < facet_cols; ++fc) {
            const int px = kMargin + fc * (panel_w + kGap);
            const int py = kTitle + fr * (panel_h + kGap + kPanelTitle) + kPanelTitle;
            std::string name;
            if (L.facet_rows)
                name += space.factors[*L.facet_rows].name + "=" + value_text(space.factors[*L.facet_rows], fr);
            if (L.facet_cols)
                name += (name.empty() ? "" : ", ") + space.factors[*L.facet_cols].name + "=" +
                        value_text(space.factors[*L.facet_cols], fc);
            svg << "<g class=\"panel\">\n<text class=\"panel-title\" x=\"" << px << "\" y=\"" << py - 5 << "\">"
                << escape(name) << "</text>\n";
            for (int dr = 0; dr < rows; ++dr)
                for (int c = 0; c < columns; ++c) {
                    Positions pos = seed_pos;
                    pos[L.grid_x] = static_cast<std::uint64_t>(c);
                    if (L.grid_y != L.grid_x)
                        pos[L.grid_y] = static_cast<std::uint64_t>(L.origin_bottom ? rows - 1 - dr : dr);
                    if (L.facet_rows) pos[*L.facet_rows] = static_cast<std::uint64_t>(fr);
                    if (L.facet_cols) pos[*L.facet_cols] = static_cast<std::uint64_t>(fc);
                    const StateIndex s = state_index(space, pos);
                    const int x = px + c * kCell, y = py + dr * kCell;
                    auto rect = [&](const char* cls, int inset, const std::string& attrs) {
                        svg << "<rect class=\"" << cls << "\" x=\"" << x + inset << "\" y=\"" << y + inset
                            << "\" width=\"" << kCell - 2 * inset << "\" height=\"" << kCell - 2 * inset << "\" "
                            << attrs << "/>\n";
                    };
                    rect("cell", 0, "fill=\"#FFFFFF\" stroke=\"#DDDDDD\"");
                    if (validity && !validity->valid(s)) {  // a state that cannot exist: grey, crossed
                        rect("invalid", 1, "fill=\"#BBBBBB\"");
                        svg << "<path class=\"invalid-cross\" d=\"M" << x + 4 << " " << y + 4 << " L" << x + kCell - 4
                            << " " << y + kCell - 4 << " M" << x + kCell - 4 << " " << y + 4 << " L" << x + 4 << " "
                            << y + kCell - 4 << "\" stroke=\"#777777\" stroke-width=\"1.5\"/>\n";
                    }
                    if (!options.policy.empty() && options.policy[s] != kInvalidState)
                        rect("policy", 1,
                             std::string("fill=\"") + colour(options.policy[s]) + "\" fill-opacity=\"0.25\"");
                    if (show_region && pic.region.count(s))
                        rect("region", 1,
                             std::string("fill=\"") + colour(pic.seed_action) + "\" fill-opacity=\"0.85\"");
                    if (show_region)
                        if (auto b = boundary.find(s); b != boundary.end())
                            rect("cf-boundary", 3,
                                 std::string("fill=\"none\" stroke=\"") + colour(b->second->action) +
                                     "\" stroke-width=\"3\"");
                    if (show_cf)
                        if (auto m = minimal.find(s); m != minimal.end()) {
                            const std::string fill = colour(m->second->action);
                            if (show_region)
                                svg << "<circle class=\"cf-min\" cx=\"" << x + kCell / 2 << "\" cy=\"" << y + kCell / 2
                                    << "\" r=\"6\" fill=\"" << fill << "\" stroke=\"#000000\"/>\n";
                            else
                                rect("cf-min", 1, "fill=\"" + fill + "\"");
                        }
                    if (auto t = targets.find(s); t != targets.end())  // a diamond in the target action's colour
                        svg << "<path class=\"target\" d=\"M" << x + kCell / 2 << " " << y + 3 << " L" << x + kCell - 3
                            << " " << y + kCell / 2 << " L" << x + kCell / 2 << " " << y + kCell - 3 << " L" << x + 3
                            << " " << y + kCell / 2 << " Z\" fill=\"none\" stroke=\"" << colour(t->second->action)
                            << "\" stroke-width=\"3\"/>\n";
                    if (s == pic.seed)  // a white disc ringed in the seed action's colour, an S on it
                        svg << "<g class=\"seed\"><circle cx=\"" << x + kCell / 2 << "\" cy=\"" << y + kCell / 2
                            << "\" r=\"9\" fill=\"#FFFFFF\" stroke=\"" << colour(pic.seed_action)
                            << "\" stroke-width=\"3\"/><text x=\"" << x + kCell / 2 << "\" y=\"" << y + kCell / 2 + 4
                            << "\" text-anchor=\"middle\" font-size=\"12\" font-weight=\"bold\">S</text></g>\n";
                }
            for (const Landmark& m : L.landmarks) {
                const int row = L.origin_bottom ? rows - 1 - m.row : m.row;
                svg << "<text class=\"landmark\" x=\"" << px + m.column * kCell + 3 << "\" y=\""
                    << py + row * kCell + 10 << "\" font-size=\"9\" fill=\"#333333\">" << escape(m.label)
                    << "</text>\n";
            }
            for (const Wall& w : L.walls) {
                auto ypix = [&](int edge) { return py + (L.origin_bottom ? rows - edge : edge) * kCell; };
                svg << "<line class=\"wall\" x1=\"" << px + w.x0 * kCell << "\" y1=\"" << ypix(w.y0) << "\" x2=\""
                    << px + w.x1 * kCell << "\" y2=\"" << ypix(w.y1) << "\" stroke=\"#000000\" stroke-width=\"4\"/>\n";
            }
            if (L.outline)
                svg << "<rect class=\"frame\" x=\"" << px << "\" y=\"" << py << "\" width=\"" << panel_w
                    << "\" height=\"" << panel_h << "\" fill=\"none\" stroke=\"#000000\" stroke-width=\"2\"/>\n";
            svg << "</g>\n";
        }

    int ly = kTitle + kLine;
    svg << "<g class=\"legend\">\n<text x=\"" << legend_x << "\" y=\"" << ly
        << "\" font-weight=\"bold\">Actions</text>\n";
    for (const auto& [fill, text] : legend) {
        ly += kLine;
        svg << "<rect class=\"swatch\" x=\"" << legend_x << "\" y=\"" << ly - 11
            << "\" width=\"12\" height=\"12\" fill=\"" << fill << "\"/>\n<text x=\"" << legend_x + 18 << "\" y=\"" << ly
            << "\">" << escape(text) << "</text>\n";
    }
    ly += kLine * 2;
    svg << "<text x=\"" << legend_x << "\" y=\"" << ly
        << "\" font-weight=\"bold\">Minimal counterfactuals (ρ=" << escape(pic.rho) << ")</text>\n";
    for (const auto& [fill, text] : changes) {
        ly += kLine;
        svg << "<rect class=\"swatch\" x=\"" << legend_x << "\" y=\"" << ly - 11
            << "\" width=\"12\" height=\"12\" fill=\"" << fill << "\"/>\n<text class=\"change\" x=\"" << legend_x + 18
            << "\" y=\"" << ly << "\">" << escape(text) << "</text>\n";
    }
    if (!target_legend.empty()) {
        ly += kLine * 2;
        svg << "<text x=\"" << legend_x << "\" y=\"" << ly << "\" font-weight=\"bold\">Targets (diamonds)</text>\n";
        for (const auto& [fill, text] : target_legend) {
            ly += kLine;
            if (!fill.empty())
                svg << "<rect class=\"swatch\" x=\"" << legend_x << "\" y=\"" << ly - 11
                    << "\" width=\"12\" height=\"12\" fill=\"" << fill << "\"/>\n";
            svg << "<text class=\"target-line\" x=\"" << legend_x + (fill.empty() ? 0 : 18) << "\" y=\"" << ly << "\">"
                << escape(text) << "</text>\n";
        }
    }
    svg << "</g>\n</svg>\n";
    return svg.str();
}

std::string render_html(const Spec& spec, const std::string& report_json, const RenderOptions& options,
                        const std::string& source) {
    const std::string svg = render_svg(spec, report_json, options, source);
    const Picture pic = read_picture(spec, report_json, source, false);
    std::ostringstream html;
    html << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>rrcf: " << escape(pic.title)
         << "</title>\n<style>\nbody { font-family: sans-serif; margin: 24px; color: #222222; }\n"
            "table { border-collapse: collapse; margin-top: 8px; }\n"
            "td, th { border: 1px solid #CCCCCC; padding: 3px 8px; text-align: left; }\n"
            ".swatch { display: inline-block; width: 10px; height: 10px; margin-right: 6px; "
            "}\n</style>\n</head>\n<body>\n";
    html << "<h1>" << escape(pic.title) << "</h1>\n<p>Mode " << escape(pic.mode) << "; robustness region "
         << pic.region_size << " states; ρ = " << escape(pic.rho) << " (" << escape(pic.status) << "); "
         << pic.minimal.size() << " minimal counterfactuals; policy " << escape(pic.policy) << ".</p>\n";
    html << svg;
    html << "<h2>Minimal counterfactuals</h2>\n<table>\n<tr><th>state</th><th>changes</th><th>action</th></tr>\n";
    for (const Counterfactual& c : pic.minimal)
        html << "<tr><td>" << escape(state_text(spec.space, c.state)) << "</td><td>" << escape(c.changes)
             << "</td><td><span class=\"swatch\" style=\"background:" << colour(c.action) << "\"></span>"
             << escape(spec.actions[static_cast<std::size_t>(c.action)]) << "</td></tr>\n";
    html << "</table>\n";
    if (!pic.target_lines.empty()) {
        html << "<h2>Targets</h2>\n<ul>\n";
        for (const std::string& line : pic.target_lines) html << "<li>" << escape(line) << "</li>\n";
        html << "</ul>\n<table>\n<tr><th>state</th><th>changes</th><th>action</th></tr>\n";
        for (const Counterfactual& c : pic.targets)
            html << "<tr><td>" << escape(state_text(spec.space, c.state)) << "</td><td>" << escape(c.changes)
                 << "</td><td>" << escape(spec.actions[static_cast<std::size_t>(c.action)]) << "</td></tr>\n";
        html << "</table>\n";
    }
    html << "</body>\n</html>\n";
    return html.str();
}

}  // namespace rrcf
