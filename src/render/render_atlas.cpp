// The atlas picture: the render layout's panels, every cell one state of the
// slice through `at`, coloured by its rho or by its action with the borders
// between regions drawn; a legend for every colour and mark used. Laid out from
// its text like the explanation picture (text_metrics).
#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "render/panel_svg.hpp"
#include "render/picture.hpp"
#include "render/text_metrics.hpp"
#include "rrcf/render.hpp"

namespace rrcf {

namespace {

using picture::colour;
using picture::escape;
using picture::text_width;
using picture::wrap;

constexpr int kCell = 26, kGap = 22, kMargin = 16, kTextSize = 12, kTitleSize = 16, kLine = 18, kMinWidth = 520;
constexpr std::uint32_t kNone = Atlas::kNone;

// Rho as colour: dark red (fragile, rho 1) to pale yellow; ColorBrewer's YlOrRd, reversed.
const char* rho_colour(std::uint32_t rho, std::uint32_t max_rho) {
    static const char* const kRamp[] = {"#BD0026", "#E31A1C", "#FC4E2A", "#FD8D3C", "#FEB24C", "#FED976", "#FFFFB2"};
    if (max_rho <= 1) return kRamp[0];
    const double t = static_cast<double>(rho - 1) / static_cast<double>(max_rho - 1);
    return kRamp[std::min<std::size_t>(6, static_cast<std::size_t>(std::lround(t * 6)))];
}

class AtlasPicture {
public:
    AtlasPicture(const Spec& spec, const Atlas& atlas, AtlasView view, StateIndex at, const std::string& policy)
        : spec_(spec), space_(spec.space), atlas_(atlas), view_(view), frame_(picture::frame_of(spec)),
          at_(positions_of(space_, at)), policy_(policy) {
        for_each_cell([&](int, int, int, int, StateIndex s) {
            if (atlas_.action[s] < 0)
                ++invalid_;
            else if (atlas_.rho[s] == kNone)
                ++no_rho_;
            else
                rho_used_[atlas_.rho[s]] = true, max_rho_ = std::max(max_rho_, atlas_.rho[s]);
        });
        build_legend();
        lay_out();
    }

    std::string draw() {
        svg_ << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width_ << "\" height=\"" << height_
             << "\" viewBox=\"0 0 " << width_ << " " << height_
             << "\" font-family=\"DejaVu Sans, Verdana, sans-serif\" font-size=\"" << kTextSize << "\">\n"
             << "<rect class=\"background\" x=\"0\" y=\"0\" width=\"" << width_ << "\" height=\"" << height_
             << "\" fill=\"#FFFFFF\"/>\n";
        int y = kMargin;
        for (const std::string& l : title_)
            svg_ << "<text class=\"title\" x=\"" << kMargin << "\" y=\"" << (y += 20) - 4
                 << "\" font-size=\"16\" font-weight=\"bold\">" << escape(l) << "</text>\n";
        for (const std::string& l : caption_)
            svg_ << "<text class=\"caption\" x=\"" << kMargin << "\" y=\"" << (y += 16) - 3 << "\" fill=\"#444444\">"
                 << escape(l) << "</text>\n";
        for (int fr = 0; fr < frame_.facet_rows; ++fr)
            for (int fc = 0; fc < frame_.facet_cols; ++fc) draw_panel(fr, fc);
        draw_legend();
        svg_ << "</svg>\n";
        return svg_.str();
    }

private:
    struct Line {
        std::string colour, text;  // colour "" for a heading or plain text
        bool heading = false, cross = false;
    };

    StateIndex state_at(int fr, int fc, int c, int dr) const { return frame_.state_at(space_, at_, fr, fc, c, dr); }
    template <class F>
    void for_each_cell(F&& f) const {
        frame_.for_each_cell(space_, at_, f);
    }
    std::string panel_name(int fr, int fc) const { return frame_.panel_name(space_, fr, fc); }

    void build_legend() {
        if (view_ == AtlasView::rho) {
            legend_.push_back({"", "ρ: distance to another action", true});
            for (const auto& [rho, used] : rho_used_)
                legend_.push_back({rho_colour(rho, max_rho_), "ρ = " + std::to_string(rho)});
            if (no_rho_) legend_.push_back({"#FFFFFF", "no other action in the slice"});
        } else {
            legend_.push_back({"", "Actions (thin lines: region borders)", true});
            for (std::size_t a = 0; a < spec_.actions.size(); ++a)
                legend_.push_back({colour(static_cast<ActionId>(a)), spec_.actions[a]});
        }
        if (invalid_) legend_.push_back({"#BBBBBB", "invalid state (the spec's constraints)", false, true});
        if (!frame_.layout.walls.empty()) legend_.push_back({"", "thick lines: the spec's walls"});
    }

    void lay_out() {
        panel_w_ = frame_.columns * kCell;
        panel_h_ = frame_.rows * kCell;
        slot_w_ = panel_w_;
        for (int fr = 0; fr < frame_.facet_rows; ++fr)
            for (int fc = 0; fc < frame_.facet_cols; ++fc) {
                const std::string name = panel_name(fr, fc);
                if (name.empty()) continue;
                title_lines_ = std::max(title_lines_, static_cast<int>(wrap(name, slot_w_, kTextSize).size()));
            }
        title_h_ = title_lines_ ? title_lines_ * 15 + 4 : 0;
        ticks_ = picture::tick_room(space_, frame_, kCell);
        legend_x_ = kMargin + frame_.facet_cols * (ticks_.left + slot_w_ + kGap) + 6;
        int legend_w = 0;
        for (const Line& l : legend_)
            legend_w = std::max(legend_w, (l.colour.empty() && !l.cross ? 0 : 18) +
                                              static_cast<int>(std::ceil(text_width(l.text, kTextSize, l.heading))));
        width_ = std::max(legend_x_ + legend_w + kMargin, kMinWidth);
        std::string held;
        const RenderLayout& L = frame_.layout;
        for (std::size_t j = 0; j < space_.factors.size(); ++j)
            if (frame_.held(j))
                held +=
                    (held.empty() ? "" : ", ") + space_.factors[j].name + "=" + value_text(space_.factors[j], at_[j]);
        title_ = wrap(
            std::string("Atlas of ") + policy_ + (view_ == AtlasView::rho ? ": ρ of every state" : ": its regions"),
            width_ - 2 * kMargin, kTitleSize, true);
        std::string caption = picture::counted(atlas_.valid_states, "valid state") + ", " +
                              picture::counted(atlas_.regions.size(), "region") + "; columns " +
                              space_.factors[L.grid_x].name + " (first on the left), rows " +
                              space_.factors[L.grid_y].name +
                              (L.origin_bottom ? " (first at the bottom)" : " (first at the top)");
        if (!held.empty()) caption += "; the slice " + held;
        caption_ = wrap(caption, width_ - 2 * kMargin, kTextSize);
        header_h_ = kMargin + static_cast<int>(title_.size()) * 20 + static_cast<int>(caption_.size()) * 16;
        const int panels = header_h_ + kGap + frame_.facet_rows * (title_h_ + ticks_.top + panel_h_ + kGap);
        height_ = std::max(panels, header_h_ + kGap + static_cast<int>(legend_.size()) * kLine) + kMargin;
    }

    int panel_x(int fc) const { return kMargin + fc * (ticks_.left + slot_w_ + kGap) + ticks_.left; }
    int panel_y(int fr) const {
        return header_h_ + kGap + fr * (title_h_ + ticks_.top + panel_h_ + kGap) + title_h_ + ticks_.top;
    }

    void draw_panel(int fr, int fc) {
        const int px = panel_x(fc), py = panel_y(fr);
        svg_ << "<g class=\"panel\">\n";
        const std::string name = panel_name(fr, fc);
        if (!name.empty()) {
            const auto lines = wrap(name, slot_w_, kTextSize);
            int y = py - ticks_.top - 5 - (static_cast<int>(lines.size()) - 1) * 15;
            for (const std::string& l : lines)
                svg_ << "<text class=\"panel-title\" x=\"" << px << "\" y=\"" << y << "\">" << escape(l) << "</text>\n",
                    y += 15;
        }
        for (int dr = 0; dr < frame_.rows; ++dr)
            for (int c = 0; c < frame_.columns; ++c) draw_cell(fr, fc, c, dr, px + c * kCell, py + dr * kCell);
        svg_ << borders_.str();  // over every cell
        borders_.str("");
        picture::draw_ticks(svg_, space_, frame_, ticks_, kCell, px, py);
        picture::draw_overlay(svg_, frame_, kCell, px, py, 1);
        svg_ << "</g>\n";
    }

    void draw_cell(int fr, int fc, int c, int dr, int x, int y) {
        const StateIndex s = state_at(fr, fc, c, dr);
        std::string fill = "#BBBBBB";
        if (atlas_.action[s] >= 0)
            fill = view_ == AtlasView::region ? colour(atlas_.action[s])
                   : atlas_.rho[s] == kNone   ? "#FFFFFF"
                                              : rho_colour(atlas_.rho[s], max_rho_);
        svg_ << "<rect class=\"" << (atlas_.action[s] < 0 ? "invalid" : "cell") << "\" x=\"" << x << "\" y=\"" << y
             << "\" width=\"" << kCell << "\" height=\"" << kCell << "\" fill=\"" << fill
             << "\" stroke=\"#FFFFFF\"/>\n";
        if (atlas_.action[s] < 0)
            svg_ << "<path class=\"invalid-cross\" d=\"M" << x + 4 << " " << y + 4 << " L" << x + kCell - 4 << " "
                 << y + kCell - 4 << " M" << x + kCell - 4 << " " << y + 4 << " L" << x + 4 << " " << y + kCell - 4
                 << "\" stroke=\"#777777\" stroke-width=\"1.5\"/>\n";
        if (view_ != AtlasView::region) return;
        // The border to the right and below where the region changes (drawn once per edge).
        const auto other = [&](int c2, int dr2) {
            return atlas_.region[state_at(fr, fc, c2, dr2)] != atlas_.region[s];
        };
        if (c + 1 < frame_.columns && other(c + 1, dr))
            borders_ << "<line class=\"border\" x1=\"" << x + kCell << "\" y1=\"" << y << "\" x2=\"" << x + kCell
                     << "\" y2=\"" << y + kCell << "\" stroke=\"#333333\" stroke-width=\"2\"/>\n";
        if (dr + 1 < frame_.rows && other(c, dr + 1))
            borders_ << "<line class=\"border\" x1=\"" << x << "\" y1=\"" << y + kCell << "\" x2=\"" << x + kCell
                     << "\" y2=\"" << y + kCell << "\" stroke=\"#000000\" stroke-width=\"2\"/>\n";
    }

    void draw_legend() {
        int y = header_h_ + kGap;
        svg_ << "<g class=\"legend\">\n";
        for (const Line& l : legend_) {
            y += kLine;
            const bool keyed = !l.colour.empty() || l.cross;
            if (!l.colour.empty())
                svg_ << "<rect class=\"swatch\" x=\"" << legend_x_ << "\" y=\"" << y - 15
                     << "\" width=\"12\" height=\"12\" fill=\"" << l.colour << "\" stroke=\"#999999\"/>\n";
            svg_ << "<text x=\"" << legend_x_ + (keyed ? 18 : 0) << "\" y=\"" << y - 4 << "\""
                 << (l.heading ? " font-weight=\"bold\"" : "") << ">" << escape(l.text) << "</text>\n";
        }
        svg_ << "</g>\n";
    }

    const Spec& spec_;
    const Space& space_;
    const Atlas& atlas_;
    const AtlasView view_;
    const picture::Frame frame_;
    const Positions at_;
    const std::string policy_;
    std::map<std::uint32_t, bool> rho_used_;
    std::uint32_t max_rho_ = 1;
    std::uint64_t invalid_ = 0, no_rho_ = 0;
    std::vector<Line> legend_;
    std::vector<std::string> title_, caption_;
    picture::TickRoom ticks_;
    int panel_w_ = 0, panel_h_ = 0, slot_w_ = 0, title_lines_ = 0, title_h_ = 0, legend_x_ = 0, width_ = 0, height_ = 0,
        header_h_ = 0;
    std::ostringstream svg_, borders_;
};

}  // namespace

std::string render_atlas(PictureFormat format, const Spec& spec, const Atlas& atlas, AtlasView view, StateIndex at,
                         const std::string& policy_name) {
    const std::string svg = AtlasPicture(spec, atlas, view, at, policy_name).draw();
    switch (format) {
        case PictureFormat::svg: return svg;
        case PictureFormat::png: return picture::png_of_svg(svg, "--render");
        case PictureFormat::html:
            return "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>rrcf atlas: " +
                   escape(policy_name) + "</title>\n</head>\n<body style=\"font-family: sans-serif\">\n" + svg +
                   "</body>\n</html>\n";
    }
    return svg;
}

}  // namespace rrcf
