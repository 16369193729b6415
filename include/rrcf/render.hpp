#pragma once
// Pictures of an explanation, drawn as the thesis draws them: one panel of the
// grid per value of the facet factors, cells coloured by action, the seed
// marked. SVG (byte-stable), HTML with the SVG, a summary and tables, or PNG
// (the SVG drawn by librsvg). Pure functions; safe to call from any thread.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "rrcf/atlas.hpp"
#include "rrcf/render_layout.hpp"
#include "rrcf/space.hpp"

namespace rrcf {

struct Spec;

enum class RenderShow { region, counterfactuals, both };
inline constexpr Named<RenderShow> kRenderShowNames[] = {
    {RenderShow::region, "region"}, {RenderShow::counterfactuals, "counterfactuals"}, {RenderShow::both, "both"}};
constexpr NameTable<RenderShow> names_of(RenderShow) { return {"view", kRenderShowNames}; }

// A picture file's format, from its extension.
enum class PictureFormat { svg, html, png };
inline constexpr Named<PictureFormat> kPictureFormatNames[] = {
    {PictureFormat::svg, "svg"}, {PictureFormat::html, "html"}, {PictureFormat::png, "png"}};
constexpr NameTable<PictureFormat> names_of(PictureFormat) { return {"picture format", kPictureFormatNames}; }

// The format `path`'s extension names (.svg, .html, .png); else throws
// rrcf::Error(flag) naming the accepted extensions. For .png it loads the PNG
// backend first, so that the binary without its module rrcf-png fails here,
// before any work, with rrcf::Error naming the module.
PictureFormat picture_format_of(const std::string& path, const std::string& flag);

struct RenderOptions {
    RenderShow show = RenderShow::both;
    std::vector<ActionId> policy = {};  // when not empty: every state's action, drawn lightly underneath
    std::string policy_name = {};  // the underlay's policy, as the picture names it
    bool arrows = false;           // an arrow for each state's action where the picture shows it
    double scale = 1;              // PNG only: pixels per SVG unit (0.25 to 8; 2 doubles width and height)
};

// Throws rrcf::Error naming the spec when its picture would pass a million
// cells (grid times facets), before any work is done for it.
void check_picture_size(const Spec& spec);

// Throws rrcf::Error(flag) when --arrows cannot tell which way any of the
// spec's actions points (no render `arrows:` and no compass names), before work.
void check_arrows(const Spec& spec, const std::string& flag);

// Throws rrcf::Error naming `source` when the report does not list what is drawn,
// or as check_picture_size.
std::string render_svg(const Spec& spec, const std::string& report_json, const RenderOptions& options,
                       const std::string& source);
std::string render_html(const Spec& spec, const std::string& report_json, const RenderOptions& options,
                        const std::string& source);
// The SVG as PNG bytes; throws rrcf::Error(source) when it is too large to draw
// (more than kMaxPngPixels) or librsvg refuses it.
inline constexpr std::uint64_t kMaxPngPixels = 100'000'000;
std::string render_png(const Spec& spec, const std::string& report_json, const RenderOptions& options,
                       const std::string& source);
// rrcf atlas --render: the slice through `at` (its held factors' values) of
// the render layout, cells coloured by rho or by action with region borders.
enum class AtlasView { rho, region };
inline constexpr Named<AtlasView> kAtlasViewNames[] = {{AtlasView::rho, "rho"}, {AtlasView::region, "region"}};
constexpr NameTable<AtlasView> names_of(AtlasView) { return {"view", kAtlasViewNames}; }
std::string render_atlas(PictureFormat format, const Spec& spec, const Atlas& atlas, AtlasView view, StateIndex at,
                         const std::string& policy_name);

// rrcf compare --render: one row per seed, one picture per policy (names[p]);
// reports[seed][policy] are JSON reports listing their regions. HTML is a page
// of figures; SVG and PNG one picture of the explanations side by side.
std::string render_comparison(PictureFormat format, const Spec& spec, const std::vector<std::string>& names,
                              const std::vector<std::vector<std::string>>& reports, const std::string& source);
// Any of the three, by format.
std::string render_picture(PictureFormat format, const Spec& spec, const std::string& report_json,
                           const RenderOptions& options, const std::string& source);

}  // namespace rrcf
