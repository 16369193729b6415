#pragma once
// Pictures of an explanation, drawn as the thesis draws them: one panel of the
// grid per value of the facet factors, cells coloured by action, the seed
// marked. SVG (byte-stable), or HTML with the SVG, a summary and a table.
#include <optional>
#include <string>
#include <vector>

#include "rrcf/render_layout.hpp"
#include "rrcf/space.hpp"

namespace rrcf {

struct Spec;

enum class RenderShow { region, counterfactuals, both };
inline constexpr Named<RenderShow> kRenderShowNames[] = {
    {RenderShow::region, "region"}, {RenderShow::counterfactuals, "counterfactuals"}, {RenderShow::both, "both"}};
constexpr NameTable<RenderShow> names_of(RenderShow) { return {"view", kRenderShowNames}; }

struct RenderOptions {
    RenderShow show = RenderShow::both;
    std::vector<ActionId> policy;  // when not empty: every state's action, drawn lightly underneath
};

// Throws rrcf::Error naming the spec when its picture would pass a million
// cells (grid times facets), before any work is done for it.
void check_picture_size(const Spec& spec);

// Throws rrcf::Error naming `source` when the report does not list what is drawn,
// or as check_picture_size.
std::string render_svg(const Spec& spec, const std::string& report_json, const RenderOptions& options,
                       const std::string& source);
std::string render_html(const Spec& spec, const std::string& report_json, const RenderOptions& options,
                        const std::string& source);

}  // namespace rrcf
