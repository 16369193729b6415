// The SVG picture: a title and caption, one panel of the grid per facet value,
// and a legend naming every mark drawn. The layout is computed from the text it
// holds (text_metrics), so nothing overlaps or leaves the canvas at any size;
// every cell is drawn in a fixed order so the bytes are stable.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <sstream>

#include "render/panel_svg.hpp"
#include "render/picture.hpp"
#include "render/text_metrics.hpp"
#include "rrcf/error.hpp"
#include "rrcf/render.hpp"

namespace rrcf {

namespace {

using picture::colour;
using picture::escape;
using picture::Frame;
using picture::Mark;
using picture::Picture;
using picture::text_width;
using picture::wrap;

// Pixels. Line heights leave 1.17 em (DejaVu's ascent plus descent) or more.
constexpr int kCell = 26, kGap = 22, kMargin = 16, kMinWidth = 520;
constexpr int kTitleSize = 16, kTitleLine = 20, kTextSize = 12, kCaptionLine = 16, kPanelLine = 15, kLegendLine = 18;
constexpr int kLegendIndent = 18, kLegendTextMax = 380, kListMax = 24, kTargetListMax = 12;

// The glyph drawn before a legend line.
enum class Key { none, heading, swatch, seed, region, boundary, minimal, target, invalid, underlay, plain };

struct LegendLine {
    Key key = Key::none;
    std::string colour;  // of the swatch or sample
    std::string text;
    const char* cls = "";  // the text's class, for tests and styling
};

// What the cells of the picture show, counted before anything is drawn.
struct Drawn {
    std::uint64_t region = 0, boundary = 0, minimal = 0, targets = 0, invalid = 0, underlay = 0;
    std::uint64_t plain = 0;  // valid states with no mark and no underlay: white
};

// Pixel positions, from the text they hold.
struct Layout {
    picture::TickRoom ticks;
    int panel_w = 0, panel_h = 0, slot_w = 0, panel_title_lines = 0, panel_title_h = 0;
    int width = 0, height = 0, header_h = 0, legend_x = 0, legend_w = 0;
    std::vector<std::string> title, caption;
    std::vector<std::vector<std::string>> legend;  // each legend line, wrapped
    int panel_x(int fc) const { return kMargin + fc * (ticks.left + slot_w + kGap) + ticks.left; }
    int panel_y(int fr) const {
        return header_h + kGap + fr * (panel_title_h + ticks.top + panel_h + kGap) + panel_title_h + ticks.top;
    }
};

class SvgPicture {
public:
    SvgPicture(const Spec& spec, const Picture& pic, const RenderOptions& options)
        : spec_(spec), space_(spec.space), pic_(pic), options_(options), frame_(picture::frame_of(spec)),
          seed_pos_(positions_of(space_, pic.seed)), validity_(make_state_filter(space_, spec.validity)),
          show_region_(options.show != RenderShow::counterfactuals), show_cf_(options.show != RenderShow::region) {
        if (options.arrows) arrows_ = picture::action_directions(spec, "--arrows");
        for (const Mark& m : pic.boundary) boundary_[m.state] = &m;
        for (const Mark& m : pic.minimal) minimal_[m.state] = &m;
        for (const Mark& m : pic.targets) targets_[m.state] = &m;
        count_drawn();
        build_legend();
        lay_out();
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
    const std::string& label(ActionId a) const { return spec_.actions[static_cast<std::size_t>(a)]; }
    bool held(std::size_t j) const { return frame_.held(j); }
    StateIndex state_at(int fr, int fc, int c, int dr) const {
        return frame_.state_at(space_, seed_pos_, fr, fc, c, dr);
    }
    template <typename F>
    void for_each_cell(F&& f) const {
        frame_.for_each_cell(space_, seed_pos_, f);
    }

    void count_drawn() {
        for_each_cell([&](int, int, int, int, StateIndex s) {
            drawn_.invalid += validity_ && !validity_->valid(s);
            drawn_.underlay += !options_.policy.empty() && options_.policy[s] != kInvalidState;
            drawn_.region += show_region_ && pic_.region.count(s);
            drawn_.boundary += show_region_ && boundary_.count(s);
            drawn_.minimal += show_cf_ && minimal_.count(s);
            drawn_.targets += targets_.count(s);
            const bool invalid = validity_ && !validity_->valid(s);
            const bool marked = (show_region_ && (pic_.region.count(s) || boundary_.count(s))) ||
                                (show_cf_ && minimal_.count(s)) || targets_.count(s) || s == pic_.seed;
            drawn_.plain += !invalid && !marked && options_.policy.empty();
        });
    }

    // Sections, top down: actions, the marks drawn, the minimal counterfactuals
    // (kListMax at most), the targets.
    void build_legend() {
        legend_.push_back({Key::heading, "", "Actions", ""});
        for (std::size_t a = 0; a < spec_.actions.size(); ++a)
            legend_.push_back({Key::swatch, colour(static_cast<ActionId>(a)), spec_.actions[a], ""});
        legend_.push_back({});
        legend_.push_back({Key::heading, "", "Marks", ""});
        add_marks();
        legend_.push_back({});
        legend_.push_back({Key::heading, "", "Minimal counterfactuals (ρ=" + pic_.rho + ")", ""});
        add_list(pic_.minimal, pic_.minimal_count, kListMax, "change");
        if (show_cf_) not_drawn(pic_.minimal.size(), pic_.minimal_count, drawn_.minimal);
        if (pic_.target_lines.empty()) return;
        legend_.push_back({});
        legend_.push_back({Key::heading, "", "Targets (diamonds)", ""});
        for (const std::string& line : pic_.target_lines) legend_.push_back({Key::none, "", line, "target-line"});
        add_list(pic_.targets, pic_.target_count, kTargetListMax, "target-line");
        not_drawn(pic_.targets.size(), pic_.target_count, drawn_.targets);
    }

    // How many of a list the cells do not show, and why.
    void not_drawn(std::uint64_t listed, std::uint64_t total, std::uint64_t drawn) {
        if (drawn < listed)
            legend_.push_back({Key::none, "",
                               std::to_string(listed - drawn) + " of " + std::to_string(listed) +
                                   (listed < total ? " listed" : "") +
                                   " not drawn: outside this slice (they change a held factor)",
                               "outside"});
        if (listed < total)
            legend_.push_back({Key::none, "",
                               std::to_string(total - listed) + " more not in the report (--region-output list)",
                               "outside"});
    }

    void add_marks() {
        const std::string seed_colour = colour(pic_.seed_action);
        legend_.push_back({Key::seed, seed_colour, "S: the seed, " + label(pic_.seed_action), "mark"});
        if (show_region_)
            legend_.push_back({Key::region, seed_colour,
                               "robustness region: " + picture::counted(pic_.region_size, "state") + ", " +
                                   std::to_string(drawn_.region) + " drawn",
                               "mark"});
        if (drawn_.boundary)
            legend_.push_back({Key::boundary, "#555555", "boundary state, outlined in its action", "mark"});
        if (drawn_.minimal)
            legend_.push_back({Key::minimal, "#555555", "minimal counterfactual, disc in its action", "mark"});
        if (drawn_.targets)
            legend_.push_back({Key::target, "#555555", "nearest state of a target, diamond in its action", "mark"});
        if (drawn_.invalid) legend_.push_back({Key::invalid, "", "invalid state (the spec's constraints)", "mark"});
        if (drawn_.plain) legend_.push_back({Key::plain, "", "any other state", "mark"});
        if (drawn_.underlay)
            legend_.push_back(
                {Key::underlay, seed_colour, "light fill: the action of " + options_.policy_name, "mark"});
        if (!arrows_.empty()) legend_.push_back({Key::none, "", arrow_legend(), "mark"});
    }

    // "arrows: a state's action where the picture shows it (SOUTH ↓, NORTH ↑)".
    std::string arrow_legend() const {
        std::string pairs;
        for (std::size_t a = 0; a < arrows_.size(); ++a)
            if (arrows_[a] != Direction::none)
                pairs += (pairs.empty() ? "" : ", ") + spec_.actions[a] + " " + picture::arrow_glyph(arrows_[a]);
        return "arrows: a state's action where the picture shows it (" + pairs + ")";
    }

    // The action the picture knows for `s`, for its arrow: the underlay's, the
    // region's, or a mark's; kInvalidState when it shows none.
    ActionId known_action(StateIndex s) const {
        if (!options_.policy.empty()) return options_.policy[s] == kInvalidState ? kInvalidState : options_.policy[s];
        if (show_region_ && pic_.region.count(s)) return pic_.seed_action;
        const auto in = [s](const std::unordered_map<StateIndex, const Mark*>& marks) {
            const auto m = marks.find(s);
            return m == marks.end() ? kInvalidState : m->second->action;
        };
        if (const ActionId a = show_region_ ? in(boundary_) : kInvalidState; a != kInvalidState) return a;
        if (const ActionId a = show_cf_ ? in(minimal_) : kInvalidState; a != kInvalidState) return a;
        return in(targets_);
    }

    void add_list(const std::vector<Mark>& marks, std::uint64_t total, std::size_t most, const char* cls) {
        for (std::size_t i = 0; i < marks.size() && i < most; ++i)
            legend_.push_back(
                {Key::swatch, colour(marks[i].action), marks[i].changes + " ⇒ " + label(marks[i].action), cls});
        if (total > most)
            legend_.push_back({Key::none, "",
                               "… " + std::to_string(total - std::min<std::uint64_t>(most, marks.size())) + " more",
                               cls});
    }

    std::string panel_name(int fr, int fc) const { return frame_.panel_name(space_, fr, fc); }

    std::string caption() const {
        const RenderLayout& L = frame_.layout;
        std::string held_at;  // the factors neither grid nor facet: fixed at the seed's values
        for (std::size_t j = 0; j < space_.factors.size(); ++j)
            if (held(j))
                held_at += (held_at.empty() ? "" : ", ") + space_.factors[j].name + "=" +
                           value_text(space_.factors[j], seed_pos_[j]);
        std::string text = pic_.mode + " search, policy " + pic_.policy + "; columns " + space_.factors[L.grid_x].name +
                           " (first on the left), rows " + space_.factors[L.grid_y].name +
                           (L.origin_bottom ? " (first at the bottom)" : " (first at the top)");
        if (!held_at.empty()) text += "; held at the seed: " + held_at;
        if (!options_.policy.empty()) text += "; underneath: the actions of " + options_.policy_name;
        return text;
    }

    // Panels first (their titles may widen a slot), then the legend beside
    // them, then the title and caption wrapped to the width that makes.
    void lay_out() {
        L_.panel_w = frame_.columns * kCell;
        L_.panel_h = frame_.rows * kCell;
        L_.slot_w = L_.panel_w;
        std::vector<std::string> names;
        for (int fr = 0; fr < frame_.facet_rows; ++fr)
            for (int fc = 0; fc < frame_.facet_cols; ++fc) names.push_back(panel_name(fr, fc));
        for (const std::string& name : names)  // the widest word sets the narrowest slot
            for (std::size_t start = 0, end = 0; start <= name.size(); start = end + 1) {
                end = std::min(name.find(' ', start), name.size());
                const double w = text_width(name.substr(start, end - start), kTextSize);
                L_.slot_w = std::max(L_.slot_w, static_cast<int>(std::ceil(w)));
            }
        for (const std::string& name : names)
            if (!name.empty())
                L_.panel_title_lines =
                    std::max(L_.panel_title_lines, static_cast<int>(wrap(name, L_.slot_w, kTextSize).size()));
        L_.panel_title_h = L_.panel_title_lines ? L_.panel_title_lines * kPanelLine + 4 : 0;
        L_.ticks = picture::tick_room(space_, frame_, kCell);
        L_.legend_x = kMargin + frame_.facet_cols * (L_.ticks.left + L_.slot_w + kGap) + 6;
        for (const LegendLine& line : legend_) {
            const bool bold = line.key == Key::heading;
            const int indent = indent_of(line);
            L_.legend.push_back(wrap(line.text, kLegendTextMax - indent, kTextSize, bold));
            for (const std::string& l : L_.legend.back())
                L_.legend_w =
                    std::max(L_.legend_w, indent + static_cast<int>(std::ceil(text_width(l, kTextSize, bold))));
        }
        L_.width = std::max(L_.legend_x + L_.legend_w + kMargin, kMinWidth);
        L_.title = wrap(pic_.title + " — region " + picture::counted(pic_.region_size, "state") + ", ρ=" + pic_.rho,
                        L_.width - 2 * kMargin, kTitleSize, true);
        L_.caption = wrap(caption(), L_.width - 2 * kMargin, kTextSize);
        L_.header_h = kMargin + static_cast<int>(L_.title.size()) * kTitleLine +
                      static_cast<int>(L_.caption.size()) * kCaptionLine;
        std::size_t legend_lines = 0;
        for (const auto& l : L_.legend) legend_lines += l.size();
        const int panels_bottom = L_.panel_y(frame_.facet_rows - 1) + L_.panel_h;
        const int legend_bottom = L_.header_h + kGap + static_cast<int>(legend_lines) * kLegendLine;
        L_.height = std::max(panels_bottom, legend_bottom) + kMargin;
    }

    static int indent_of(const LegendLine& line) {
        return line.key == Key::none || line.key == Key::heading ? 0 : kLegendIndent;
    }

    void draw_header() {
        svg_ << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << L_.width << "\" height=\"" << L_.height
             << "\" viewBox=\"0 0 " << L_.width << " " << L_.height
             << "\" font-family=\"DejaVu Sans, Verdana, sans-serif\" font-size=\"" << kTextSize << "\">\n";
        svg_ << "<rect class=\"background\" x=\"0\" y=\"0\" width=\"" << L_.width << "\" height=\"" << L_.height
             << "\" fill=\"#FFFFFF\"/>\n";
        int y = kMargin;
        for (const std::string& line : L_.title)
            svg_ << "<text class=\"title\" x=\"" << kMargin << "\" y=\"" << (y += kTitleLine) - 4 << "\" font-size=\""
                 << kTitleSize << "\" font-weight=\"bold\">" << escape(line) << "</text>\n";
        for (const std::string& line : L_.caption)
            svg_ << "<text class=\"caption\" x=\"" << kMargin << "\" y=\"" << (y += kCaptionLine) - 3
                 << "\" fill=\"#444444\">" << escape(line) << "</text>\n";
    }

    void draw_panel(int fr, int fc) {
        const int px = L_.panel_x(fc), py = L_.panel_y(fr);
        svg_ << "<g class=\"panel\">\n";
        const std::string name = panel_name(fr, fc);
        if (!name.empty()) {
            const std::vector<std::string> lines = wrap(name, L_.slot_w, kTextSize);
            int y = py - L_.ticks.top - 5 - (static_cast<int>(lines.size()) - 1) * kPanelLine;
            for (const std::string& line : lines) {
                svg_ << "<text class=\"panel-title\" x=\"" << px << "\" y=\"" << y << "\">" << escape(line)
                     << "</text>\n";
                y += kPanelLine;
            }
        }
        for (int dr = 0; dr < frame_.rows; ++dr)
            for (int c = 0; c < frame_.columns; ++c)
                draw_cell(state_at(fr, fc, c, dr), px + c * kCell, py + dr * kCell);
        picture::draw_ticks(svg_, space_, frame_, L_.ticks, kCell, px, py);
        picture::draw_overlay(svg_, frame_, kCell, px, py, 2);
        svg_ << "</g>\n";
    }

    void rect(int x, int y, const char* cls, int inset, const std::string& attrs, int size = kCell) {
        svg_ << "<rect class=\"" << cls << "\" x=\"" << x + inset << "\" y=\"" << y + inset << "\" width=\""
             << size - 2 * inset << "\" height=\"" << size - 2 * inset << "\" " << attrs << "/>\n";
    }
    void cross(int x, int y, int size, const char* cls) {
        svg_ << "<path class=\"" << cls << "\" d=\"M" << x + 4 << " " << y + 4 << " L" << x + size - 4 << " "
             << y + size - 4 << " M" << x + size - 4 << " " << y + 4 << " L" << x + 4 << " " << y + size - 4
             << "\" stroke=\"#777777\" stroke-width=\"1.5\"/>\n";
    }
    void diamond(int x, int y, int size, const char* cls, const std::string& stroke) {
        svg_ << "<path class=\"" << cls << "\" d=\"M" << x + size / 2 << " " << y + 3 << " L" << x + size - 3 << " "
             << y + size / 2 << " L" << x + size / 2 << " " << y + size - 3 << " L" << x + 3 << " " << y + size / 2
             << " Z\" fill=\"none\" stroke=\"" << stroke << "\" stroke-width=\"3\"/>\n";
    }
    void disc(int cx, int cy, int r, const char* cls, const std::string& fill, const std::string& stroke,
              int stroke_width) {
        svg_ << "<circle class=\"" << cls << "\" cx=\"" << cx << "\" cy=\"" << cy << "\" r=\"" << r << "\" fill=\""
             << fill << "\" stroke=\"" << stroke << "\" stroke-width=\"" << stroke_width << "\"/>\n";
    }

    // Layers, bottom up: cell, invalid cross, policy underlay, region, arrow,
    // boundary outline, minimal counterfactual, target diamond, seed disc.
    void draw_cell(StateIndex s, int x, int y) {
        rect(x, y, "cell", 0, "fill=\"#FFFFFF\" stroke=\"#DDDDDD\"");
        if (validity_ && !validity_->valid(s)) {  // a state that cannot exist: grey, crossed
            rect(x, y, "invalid", 1, "fill=\"#BBBBBB\"");
            cross(x, y, kCell, "invalid-cross");
        }
        if (!options_.policy.empty() && options_.policy[s] != kInvalidState)
            rect(x, y, "policy", 1, std::string("fill=\"") + colour(options_.policy[s]) + "\" fill-opacity=\"0.25\"");
        if (show_region_ && pic_.region.count(s))
            rect(x, y, "region", 1, std::string("fill=\"") + colour(pic_.seed_action) + "\" fill-opacity=\"0.85\"");
        if (!arrows_.empty())
            if (const ActionId a = known_action(s); a != kInvalidState)
                picture::draw_arrow(svg_, arrows_[static_cast<std::size_t>(a)], x, y, kCell);
        if (show_region_)
            if (auto b = boundary_.find(s); b != boundary_.end())
                rect(x, y, "cf-boundary", 3,
                     std::string("fill=\"none\" stroke=\"") + colour(b->second->action) + "\" stroke-width=\"3\"");
        if (show_cf_)
            if (auto m = minimal_.find(s); m != minimal_.end()) {
                const std::string fill = colour(m->second->action);
                if (show_region_)
                    disc(x + kCell / 2, y + kCell / 2, 6, "cf-min", fill, "#000000", 1);
                else
                    rect(x, y, "cf-min", 1, "fill=\"" + fill + "\"");
            }
        if (auto t = targets_.find(s); t != targets_.end()) diamond(x, y, kCell, "target", colour(t->second->action));
        if (s == pic_.seed) {  // a white disc ringed in the seed action's colour, an S on it, below any landmark
            svg_ << "<g class=\"seed\">";
            disc(x + kCell / 2, y + 16, 8, "seed-disc", "#FFFFFF", colour(pic_.seed_action), 3);
            svg_ << "<text x=\"" << x + kCell / 2 << "\" y=\"" << y + 20
                 << "\" text-anchor=\"middle\" font-size=\"10\" font-weight=\"bold\">S</text></g>\n";
        }
    }

    // The small sample of a mark before its legend line; y is the text's baseline.
    void key(const LegendLine& line, int x, int y) {
        const int top = y - 12, size = 14;
        switch (line.key) {
            case Key::none:
            case Key::heading: return;
            case Key::swatch:
                svg_ << "<rect class=\"swatch\" x=\"" << x << "\" y=\"" << y - 11
                     << "\" width=\"12\" height=\"12\" fill=\"" << line.colour << "\"/>\n";
                return;
            case Key::seed: disc(x + 7, top + 7, 5, "key", "#FFFFFF", line.colour, 3); return;
            case Key::region:
                rect(x, top, "key", 0, "fill=\"" + line.colour + "\" fill-opacity=\"0.85\"", size);
                return;
            case Key::boundary:
                rect(x, top, "key", 1, "fill=\"none\" stroke=\"" + line.colour + "\" stroke-width=\"3\"", size);
                return;
            case Key::minimal: disc(x + 7, top + 7, 5, "key", "#BBBBBB", "#000000", 1); return;
            case Key::target: diamond(x, top, size, "key", line.colour); return;
            case Key::invalid:
                rect(x, top, "key", 0, "fill=\"#BBBBBB\"", size);
                cross(x - 1, top - 1, size + 2, "key");
                return;
            case Key::underlay:
                rect(x, top, "key", 0, "fill=\"" + line.colour + "\" fill-opacity=\"0.25\"", size);
                return;
            case Key::plain: rect(x, top, "key", 0, "fill=\"#FFFFFF\" stroke=\"#999999\"", size); return;
        }
    }

    void draw_legend() {
        const int x = L_.legend_x;
        int y = L_.header_h + kGap;
        svg_ << "<g class=\"legend\">\n";
        for (std::size_t i = 0; i < legend_.size(); ++i) {
            const LegendLine& line = legend_[i];
            key(line, x, y + kLegendLine - 4);
            for (const std::string& text : L_.legend[i]) {
                y += kLegendLine;
                if (text.empty()) continue;
                svg_ << "<text";
                if (*line.cls) svg_ << " class=\"" << line.cls << "\"";
                svg_ << " x=\"" << x + indent_of(line) << "\" y=\"" << y - 4 << "\""
                     << (line.key == Key::heading ? " font-weight=\"bold\"" : "") << ">" << escape(text) << "</text>\n";
            }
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
    std::vector<Direction> arrows_;  // per action, with --arrows
    std::unordered_map<StateIndex, const Mark*> boundary_, minimal_, targets_;
    Drawn drawn_;
    std::vector<LegendLine> legend_;
    Layout L_;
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
