#pragma once
// What a picture shows of a report (private to src/render/): the marks, their
// legend texts, and the grid frame of the layout. Shared by SVG and HTML.
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "rrcf/render.hpp"
#include "rrcf/report_reader.hpp"
#include "rrcf/spec.hpp"

namespace rrcf::picture {

// Okabe & Ito's colour-blind-safe palette, one colour per action, ordered so
// that the first four (a grid world's moves) differ most, also at the
// underlay's 25%: the pale yellow, faint on white, comes last but black.
inline const char* colour(ActionId a) {
    static const char* const kPalette[] = {"#E69F00", "#0072B2", "#009E73", "#CC79A7",
                                           "#56B4E9", "#D55E00", "#F0E442", "#000000"};
    return kPalette[static_cast<std::size_t>(a) % 8];
}

std::string escape(const std::string& s);  // for SVG and HTML text and attributes

// "1 state", "12 states": a count and its noun, singular for one.
std::string counted(std::uint64_t n, const std::string& noun);

struct Mark {
    StateIndex state = 0;
    ActionId action = 0;
    std::string changes;  // "x 0→1, P R→G"
};

struct Picture {
    StateIndex seed = 0;
    ActionId seed_action = 0;
    std::string title;  // "SOUTH at (x=0,y=1,P=Y,D=G)"
    std::unordered_set<StateIndex> region;
    std::vector<Mark> minimal, boundary, targets;  // targets: the nearest states of each --target
    std::vector<std::string> target_lines;         // "why not NORTH? d=2" per target
    std::string rho, status, mode, policy;
    std::uint64_t region_size = 0;
    std::uint64_t minimal_count = 0, target_count = 0;  // the totals; the report may list fewer
};

// Throws rrcf::Error(source) when the report is not one of this spec, or does not
// list its region and `need_region`.
Picture read(const Spec& spec, const std::string& report_json, const std::string& source, bool need_region);

// The panels of a layout, in cells: the grid, and the facets around it.
struct Frame {
    RenderLayout layout;
    int columns = 0, rows = 0, facet_rows = 1, facet_cols = 1;

    // Factor j is neither grid nor facet: the picture holds it at one value.
    bool held(std::size_t j) const;
    // The state in cell (column c, drawn row dr) of panel (fr, fc), the held
    // factors at `base`'s positions.
    StateIndex state_at(const Space& space, const Positions& base, int fr, int fc, int c, int dr) const;
    // "P=R, D=Y": the facet values of panel (fr, fc); "" without facets.
    std::string panel_name(const Space& space, int fr, int fc) const;
    // Calls f(fr, fc, c, dr, state) for every cell, panel by panel, row by row.
    template <class F>
    void for_each_cell(const Space& space, const Positions& base, F&& f) const {
        for (int fr = 0; fr < facet_rows; ++fr)
            for (int fc = 0; fc < facet_cols; ++fc)
                for (int dr = 0; dr < rows; ++dr)
                    for (int c = 0; c < columns; ++c) f(fr, fc, c, dr, state_at(space, base, fr, fc, c, dr));
    }
};
Frame frame_of(const Spec& spec);

// The SVG drawn as PNG by the PNG backend (librsvg); throws rrcf::Error(source)
// as render_png, and where the binary cannot load the module rrcf-png.
std::string png_of_svg(const std::string& svg, const std::string& source);

}  // namespace rrcf::picture
