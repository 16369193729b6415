#include "render/picture.hpp"

#include <cstdint>

#include "rrcf/error.hpp"

namespace rrcf::picture {

namespace {
// A million cells make an SVG of some 100 MB, past what a browser shows.
constexpr std::uint64_t kMaxCells = 1'000'000;
}  // namespace

std::string counted(std::uint64_t n, const std::string& noun) {
    return std::to_string(n) + " " + noun + (n == 1 ? "" : "s");
}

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

namespace {

std::string change_text(const Space& space, const std::vector<FactorChange>& changes) {
    std::string s;
    for (const FactorChange& c : changes) {
        const Factor& f = space.factors[c.factor];
        s += (s.empty() ? "" : ", ") + f.name + " " + value_text(f, c.from) + "→" + value_text(f, c.to);
    }
    return s;
}

std::vector<Mark> marks(const Space& space, const std::vector<StoredCounterfactual>& list) {
    std::vector<Mark> out;
    for (const StoredCounterfactual& c : list) out.push_back({c.state, c.action, change_text(space, c.changes)});
    return out;
}

}  // namespace

Picture read(const Spec& spec, const std::string& report_json, const std::string& source, bool need_region) {
    const StoredReport r = read_report(report_json, spec, source);
    Picture p;
    p.seed = r.seed;
    p.seed_action = r.seed_action;
    p.mode = to_string(r.mode);
    p.policy = r.policy.path;
    p.status = to_string(r.status);
    p.rho = r.rho ? std::to_string(*r.rho) : "unknown";
    // As explain's text says: a nearer cell may take another action through invalid states.
    if (r.rho && r.status == CounterfactualStatus::found && r.metric_minimal == false)
        p.rho += " (boundary; not metric-minimal)";
    p.region_size = r.region_size;
    if (!r.region && need_region && r.region_boxes)
        throw Error(source,
                    "the report gives its region of " + std::to_string(r.region_size) + " states as " +
                        std::to_string(r.region_boxes->size()) + " boxes, far more cells than a picture draws",
                    "render a report of a smaller space");
    if (!r.region && need_region)
        throw Error(source, "the report does not list its region", "explain again with --region-output list");
    if (r.region) p.region.insert(r.region->begin(), r.region->end());
    p.minimal = marks(spec.space, r.minimal);
    p.minimal_count = r.minimal_count;
    if (r.boundary) p.boundary = marks(spec.space, *r.boundary);
    for (const StoredTarget& t : r.targets) {
        const std::string d = t.distance ? "d=" + std::to_string(*t.distance) : std::string(to_string(t.status));
        p.target_lines.push_back("why not " + spec.actions[static_cast<std::size_t>(t.labelled)] + "? " + d);
        for (Mark& m : marks(spec.space, t.states)) p.targets.push_back(std::move(m));
        p.target_count += t.count;
    }
    p.title = spec.actions[static_cast<std::size_t>(p.seed_action)] + " at " + state_text(spec.space, p.seed);
    return p;
}

bool Frame::held(std::size_t j) const {
    const RenderLayout& L = layout;
    return j != L.grid_x && j != L.grid_y && j != L.facet_rows.value_or(SIZE_MAX) &&
           j != L.facet_cols.value_or(SIZE_MAX);
}

StateIndex Frame::state_at(const Space& space, const Positions& base, int fr, int fc, int c, int dr) const {
    const RenderLayout& L = layout;
    Positions pos = base;
    pos[L.grid_x] = static_cast<std::uint64_t>(c);
    if (L.grid_y != L.grid_x) pos[L.grid_y] = static_cast<std::uint64_t>(L.origin_bottom ? rows - 1 - dr : dr);
    if (L.facet_rows) pos[*L.facet_rows] = static_cast<std::uint64_t>(fr);
    if (L.facet_cols) pos[*L.facet_cols] = static_cast<std::uint64_t>(fc);
    return state_index(space, pos);
}

std::string Frame::panel_name(const Space& space, int fr, int fc) const {
    std::string name;
    if (layout.facet_rows)
        name += space.factors[*layout.facet_rows].name + "=" + value_text(space.factors[*layout.facet_rows], fr);
    if (layout.facet_cols)
        name += (name.empty() ? "" : ", ") + space.factors[*layout.facet_cols].name + "=" +
                value_text(space.factors[*layout.facet_cols], fc);
    return name;
}

Frame frame_of(const Spec& spec) {
    const Space& space = spec.space;
    Frame f;
    f.layout = spec.render ? *spec.render : default_layout(space);
    const RenderLayout& L = f.layout;
    // The cell count as a product of domain sizes, each far below 2^63: checked
    // step by step so that it cannot wrap.
    std::uint64_t cells = 1;
    for (const std::optional<std::size_t> j :
         {std::optional(L.grid_x), L.grid_y == L.grid_x ? std::nullopt : std::optional(L.grid_y), L.facet_rows,
          L.facet_cols})
        if (j && (__builtin_mul_overflow(cells, space.factors[*j].size, &cells) || cells > kMaxCells))
            throw Error(spec.path.empty() ? "render" : spec.path,
                        "the picture would have more than " + std::to_string(kMaxCells) + " cells",
                        "draw fewer: choose grid and facet factors with fewer values in render:");
    f.columns = static_cast<int>(space.factors[L.grid_x].size);
    f.rows = L.grid_y == L.grid_x ? 1 : static_cast<int>(space.factors[L.grid_y].size);
    f.facet_rows = L.facet_rows ? static_cast<int>(space.factors[*L.facet_rows].size) : 1;
    f.facet_cols = L.facet_cols ? static_cast<int>(space.factors[*L.facet_cols].size) : 1;
    return f;
}

}  // namespace rrcf::picture

namespace rrcf {
void check_picture_size(const Spec& spec) { picture::frame_of(spec); }
}  // namespace rrcf
