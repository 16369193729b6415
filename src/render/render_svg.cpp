// The SVG picture: a title and caption, one panel of the grid per facet value,
// and a legend; every cell drawn in a fixed order so the bytes are stable.
#include <sstream>

#include "render/picture.hpp"
#include "rrcf/error.hpp"
#include "rrcf/render.hpp"

namespace rrcf {

namespace {

using picture::colour;
using picture::escape;
using picture::Frame;
using picture::Mark;
using picture::Picture;

using LegendLine = std::pair<std::string, std::string>;  // (swatch colour or "", text)

class SvgPicture {
public:
    SvgPicture(const Spec& spec, const Picture& pic, const RenderOptions& options)
        : spec_(spec), space_(spec.space), pic_(pic), options_(options), frame_(picture::frame_of(spec)),
          seed_pos_(positions_of(space_, pic.seed)), validity_(make_state_filter(space_, spec.validity)),
          show_region_(options.show != RenderShow::counterfactuals), show_cf_(options.show != RenderShow::region) {
        for (const Mark& m : pic.boundary) boundary_[m.state] = &m;
        for (const Mark& m : pic.minimal) minimal_[m.state] = &m;
        for (const Mark& m : pic.targets) targets_[m.state] = &m;
        build_legend();
    }

    std::string draw() {
        draw_header();
        for (int fr = 0; fr < frame_.facet_rows; ++fr)
            for (int fc = 0; fc < frame_.facet_cols; ++fc) draw_panel(fr, fc);
        draw_legend();
        svg_ << "</svg>\n";
        return svg_.str();
    }

private:
    // Legend lines: actions, the minimal counterfactuals (24 at most), the targets.
    void build_legend() {
        for (std::size_t a = 0; a < spec_.actions.size(); ++a)
            actions_.emplace_back(colour(static_cast<ActionId>(a)), spec_.actions[a]);
        for (std::size_t i = 0; i < pic_.minimal.size() && i < 24; ++i)
            changes_.emplace_back(colour(pic_.minimal[i].action),
                                  pic_.minimal[i].changes + " ⇒ " + label(pic_.minimal[i].action));
        if (pic_.minimal.size() > 24)
            changes_.emplace_back("#FFFFFF", "… " + std::to_string(pic_.minimal.size() - 24) + " more");
        for (const std::string& line : pic_.target_lines) targets_legend_.emplace_back("", line);
        for (std::size_t i = 0; i < pic_.targets.size() && i < 12; ++i)
            targets_legend_.emplace_back(colour(pic_.targets[i].action),
                                         pic_.targets[i].changes + " ⇒ " + label(pic_.targets[i].action));
    }

    const std::string& label(ActionId a) const { return spec_.actions[static_cast<std::size_t>(a)]; }

    void draw_header() {
        const std::size_t lines =
            actions_.size() + changes_.size() + 4 + (targets_legend_.empty() ? 0 : targets_legend_.size() + 2);
        const int legend_h = static_cast<int>(lines) * Frame::kLine;
        const int width = frame_.legend_x + Frame::kLegend;
        const int height =
            std::max(Frame::kTitle + frame_.facet_rows * (frame_.panel_h + Frame::kGap + Frame::kPanelTitle),
                     Frame::kTitle + legend_h) +
            Frame::kMargin;
        svg_ << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
             << "\" viewBox=\"0 0 " << width << " " << height << "\" font-family=\"sans-serif\" font-size=\"12\">\n";
        svg_ << "<rect class=\"background\" x=\"0\" y=\"0\" width=\"" << width << "\" height=\"" << height
             << "\" fill=\"#FFFFFF\"/>\n";
        svg_ << "<text class=\"title\" x=\"" << Frame::kMargin << "\" y=\"22\" font-size=\"16\" font-weight=\"bold\">"
             << escape(pic_.title) << " — region " << pic_.region_size << " states, ρ=" << escape(pic_.rho)
             << "</text>\n";
        const RenderLayout& L = frame_.layout;
        std::string held;  // the factors neither grid nor facet: fixed at the seed's values
        for (std::size_t j = 0; j < space_.factors.size(); ++j)
            if (j != L.grid_x && j != L.grid_y && j != L.facet_rows.value_or(SIZE_MAX) &&
                j != L.facet_cols.value_or(SIZE_MAX))
                held += (held.empty() ? "" : ", ") + space_.factors[j].name + "=" +
                        value_text(space_.factors[j], seed_pos_[j]);
        svg_ << "<text class=\"caption\" x=\"" << Frame::kMargin << "\" y=\"40\" fill=\"#444444\">" << escape(pic_.mode)
             << " search, policy " << escape(pic_.policy) << "; columns " << escape(space_.factors[L.grid_x].name)
             << ", rows " << escape(space_.factors[L.grid_y].name)
             << (held.empty() ? "" : "; held at the seed: " + escape(held)) << "</text>\n";
    }

    std::string panel_name(int fr, int fc) const {
        const RenderLayout& L = frame_.layout;
        std::string name;
        if (L.facet_rows)
            name += space_.factors[*L.facet_rows].name + "=" + value_text(space_.factors[*L.facet_rows], fr);
        if (L.facet_cols)
            name += (name.empty() ? "" : ", ") + space_.factors[*L.facet_cols].name + "=" +
                    value_text(space_.factors[*L.facet_cols], fc);
        return name;
    }

    // The state drawn in cell (column c, drawn row dr) of panel (fr, fc).
    StateIndex state_at(int fr, int fc, int c, int dr) const {
        const RenderLayout& L = frame_.layout;
        Positions pos = seed_pos_;
        pos[L.grid_x] = static_cast<std::uint64_t>(c);
        if (L.grid_y != L.grid_x)
            pos[L.grid_y] = static_cast<std::uint64_t>(L.origin_bottom ? frame_.rows - 1 - dr : dr);
        if (L.facet_rows) pos[*L.facet_rows] = static_cast<std::uint64_t>(fr);
        if (L.facet_cols) pos[*L.facet_cols] = static_cast<std::uint64_t>(fc);
        return state_index(space_, pos);
    }

    void draw_panel(int fr, int fc) {
        const int px = frame_.panel_x(fc), py = frame_.panel_y(fr);
        svg_ << "<g class=\"panel\">\n<text class=\"panel-title\" x=\"" << px << "\" y=\"" << py - 5 << "\">"
             << escape(panel_name(fr, fc)) << "</text>\n";
        for (int dr = 0; dr < frame_.rows; ++dr)
            for (int c = 0; c < frame_.columns; ++c)
                draw_cell(state_at(fr, fc, c, dr), px + c * Frame::kCell, py + dr * Frame::kCell);
        draw_overlay(px, py);
    }

    void rect(int x, int y, const char* cls, int inset, const std::string& attrs) {
        svg_ << "<rect class=\"" << cls << "\" x=\"" << x + inset << "\" y=\"" << y + inset << "\" width=\""
             << Frame::kCell - 2 * inset << "\" height=\"" << Frame::kCell - 2 * inset << "\" " << attrs << "/>\n";
    }

    // Layers, bottom up: cell, invalid cross, policy underlay, region, boundary
    // outline, minimal counterfactual, target diamond, seed disc.
    void draw_cell(StateIndex s, int x, int y) {
        constexpr int kCell = Frame::kCell;
        rect(x, y, "cell", 0, "fill=\"#FFFFFF\" stroke=\"#DDDDDD\"");
        if (validity_ && !validity_->valid(s)) {  // a state that cannot exist: grey, crossed
            rect(x, y, "invalid", 1, "fill=\"#BBBBBB\"");
            svg_ << "<path class=\"invalid-cross\" d=\"M" << x + 4 << " " << y + 4 << " L" << x + kCell - 4 << " "
                 << y + kCell - 4 << " M" << x + kCell - 4 << " " << y + 4 << " L" << x + 4 << " " << y + kCell - 4
                 << "\" stroke=\"#777777\" stroke-width=\"1.5\"/>\n";
        }
        if (!options_.policy.empty() && options_.policy[s] != kInvalidState)
            rect(x, y, "policy", 1, std::string("fill=\"") + colour(options_.policy[s]) + "\" fill-opacity=\"0.25\"");
        if (show_region_ && pic_.region.count(s))
            rect(x, y, "region", 1, std::string("fill=\"") + colour(pic_.seed_action) + "\" fill-opacity=\"0.85\"");
        if (show_region_)
            if (auto b = boundary_.find(s); b != boundary_.end())
                rect(x, y, "cf-boundary", 3,
                     std::string("fill=\"none\" stroke=\"") + colour(b->second->action) + "\" stroke-width=\"3\"");
        if (show_cf_)
            if (auto m = minimal_.find(s); m != minimal_.end()) {
                const std::string fill = colour(m->second->action);
                if (show_region_)
                    svg_ << "<circle class=\"cf-min\" cx=\"" << x + kCell / 2 << "\" cy=\"" << y + kCell / 2
                         << "\" r=\"6\" fill=\"" << fill << "\" stroke=\"#000000\"/>\n";
                else
                    rect(x, y, "cf-min", 1, "fill=\"" + fill + "\"");
            }
        if (auto t = targets_.find(s); t != targets_.end())  // a diamond in the target action's colour
            svg_ << "<path class=\"target\" d=\"M" << x + kCell / 2 << " " << y + 3 << " L" << x + kCell - 3 << " "
                 << y + kCell / 2 << " L" << x + kCell / 2 << " " << y + kCell - 3 << " L" << x + 3 << " "
                 << y + kCell / 2 << " Z\" fill=\"none\" stroke=\"" << colour(t->second->action)
                 << "\" stroke-width=\"3\"/>\n";
        if (s == pic_.seed)  // a white disc ringed in the seed action's colour, an S on it
            svg_ << "<g class=\"seed\"><circle cx=\"" << x + kCell / 2 << "\" cy=\"" << y + kCell / 2
                 << "\" r=\"9\" fill=\"#FFFFFF\" stroke=\"" << colour(pic_.seed_action)
                 << "\" stroke-width=\"3\"/><text x=\"" << x + kCell / 2 << "\" y=\"" << y + kCell / 2 + 4
                 << "\" text-anchor=\"middle\" font-size=\"12\" font-weight=\"bold\">S</text></g>\n";
    }

    // The spec's static overlay: landmarks, walls, the panel frame.
    void draw_overlay(int px, int py) {
        constexpr int kCell = Frame::kCell;
        const RenderLayout& L = frame_.layout;
        for (const Landmark& m : L.landmarks) {
            const int row = L.origin_bottom ? frame_.rows - 1 - m.row : m.row;
            svg_ << "<text class=\"landmark\" x=\"" << px + m.column * kCell + 3 << "\" y=\"" << py + row * kCell + 10
                 << "\" font-size=\"9\" fill=\"#333333\">" << escape(m.label) << "</text>\n";
        }
        for (const Wall& w : L.walls) {
            auto ypix = [&](int edge) { return py + (L.origin_bottom ? frame_.rows - edge : edge) * kCell; };
            svg_ << "<line class=\"wall\" x1=\"" << px + w.x0 * kCell << "\" y1=\"" << ypix(w.y0) << "\" x2=\""
                 << px + w.x1 * kCell << "\" y2=\"" << ypix(w.y1) << "\" stroke=\"#000000\" stroke-width=\"4\"/>\n";
        }
        if (L.outline)
            svg_ << "<rect class=\"frame\" x=\"" << px << "\" y=\"" << py << "\" width=\"" << frame_.panel_w
                 << "\" height=\"" << frame_.panel_h << "\" fill=\"none\" stroke=\"#000000\" stroke-width=\"2\"/>\n";
        svg_ << "</g>\n";
    }

    void swatch_line(int y, const LegendLine& line, const char* text_class) {
        const int x = frame_.legend_x;
        if (!line.first.empty())
            svg_ << "<rect class=\"swatch\" x=\"" << x << "\" y=\"" << y - 11 << "\" width=\"12\" height=\"12\" fill=\""
                 << line.first << "\"/>\n";
        svg_ << "<text" << text_class << " x=\"" << x + (line.first.empty() ? 0 : 18) << "\" y=\"" << y << "\">"
             << escape(line.second) << "</text>\n";
    }

    void draw_legend() {
        const int x = frame_.legend_x;
        int y = Frame::kTitle + Frame::kLine;
        svg_ << "<g class=\"legend\">\n<text x=\"" << x << "\" y=\"" << y << "\" font-weight=\"bold\">Actions</text>\n";
        for (const LegendLine& line : actions_) swatch_line(y += Frame::kLine, line, "");
        y += Frame::kLine * 2;
        svg_ << "<text x=\"" << x << "\" y=\"" << y
             << "\" font-weight=\"bold\">Minimal counterfactuals (ρ=" << escape(pic_.rho) << ")</text>\n";
        for (const LegendLine& line : changes_) swatch_line(y += Frame::kLine, line, " class=\"change\"");
        if (!targets_legend_.empty()) {
            y += Frame::kLine * 2;
            svg_ << "<text x=\"" << x << "\" y=\"" << y << "\" font-weight=\"bold\">Targets (diamonds)</text>\n";
            for (const LegendLine& line : targets_legend_)
                swatch_line(y += Frame::kLine, line, " class=\"target-line\"");
        }
        svg_ << "</g>\n";
    }

    const Spec& spec_;
    const Space& space_;
    const Picture& pic_;
    const RenderOptions& options_;
    const Frame frame_;
    const Positions seed_pos_;
    const std::unique_ptr<StateFilter> validity_;
    const bool show_region_, show_cf_;
    std::unordered_map<StateIndex, const Mark*> boundary_, minimal_, targets_;
    std::vector<LegendLine> actions_, changes_, targets_legend_;
    std::ostringstream svg_;
};

}  // namespace

std::string render_svg(const Spec& spec, const std::string& report_json, const RenderOptions& options,
                       const std::string& source) {
    const Picture pic = picture::read(spec, report_json, source, options.show != RenderShow::counterfactuals);
    if (!options.policy.empty() && options.policy.size() != spec.space.size)
        throw Error(source, "the policy does not cover the spec's states", "give the policy the report was made with");
    return SvgPicture(spec, pic, options).draw();
}

}  // namespace rrcf
