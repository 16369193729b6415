// The HTML page: a summary, the SVG picture, and tables of the minimal
// counterfactuals and the targets.
#include <sstream>

#include "render/picture.hpp"
#include "rrcf/render.hpp"

namespace rrcf {

namespace {

using picture::colour;
using picture::escape;
using picture::Mark;

void mark_table(std::ostringstream& html, const Spec& spec, const std::vector<Mark>& marks, bool swatches) {
    html << "<table>\n<tr><th>state</th><th>changes</th><th>action</th></tr>\n";
    for (const Mark& m : marks) {
        html << "<tr><td>" << escape(state_text(spec.space, m.state)) << "</td><td>" << escape(m.changes)
             << "</td><td>";
        if (swatches) html << "<span class=\"swatch\" style=\"background:" << colour(m.action) << "\"></span>";
        html << escape(spec.actions[static_cast<std::size_t>(m.action)]) << "</td></tr>\n";
    }
    html << "</table>\n";
}

}  // namespace

std::string render_html(const Spec& spec, const std::string& report_json, const RenderOptions& options,
                        const std::string& source) {
    const std::string svg = render_svg(spec, report_json, options, source);
    const picture::Picture pic = picture::read(spec, report_json, source, false);
    std::ostringstream html;
    html << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>rrcf: " << escape(pic.title)
         << "</title>\n<style>\nbody { font-family: sans-serif; margin: 24px; color: #222222; }\n"
            "table { border-collapse: collapse; margin-top: 8px; }\n"
            "td, th { border: 1px solid #CCCCCC; padding: 3px 8px; text-align: left; }\n"
            ".swatch { display: inline-block; width: 10px; height: 10px; margin-right: 6px; "
            "}\n</style>\n</head>\n<body>\n";
    html << "<h1>" << escape(pic.title) << "</h1>\n<p>Mode " << escape(pic.mode) << "; robustness region "
         << picture::counted(pic.region_size, "state") << "; ρ = " << escape(pic.rho) << " (" << escape(pic.status)
         << "); " << pic.minimal_count
         << (pic.minimal_count == 1 ? " minimal counterfactual" : " minimal counterfactuals") << "; policy "
         << escape(pic.policy);
    if (!options.policy.empty()) html << "; drawn underneath: the actions of " << escape(options.policy_name);
    html << ".</p>\n";
    html << svg;
    html << "<h2>Minimal counterfactuals</h2>\n";
    if (pic.minimal.size() < pic.minimal_count)
        html << "<p>The first " << pic.minimal.size() << " of " << pic.minimal_count
             << " (the report lists no more; --region-output list lists them all).</p>\n";
    mark_table(html, spec, pic.minimal, true);
    if (!pic.target_lines.empty()) {
        html << "<h2>Targets</h2>\n<ul>\n";
        for (const std::string& line : pic.target_lines) html << "<li>" << escape(line) << "</li>\n";
        html << "</ul>\n";
        mark_table(html, spec, pic.targets, false);
    }
    html << "</body>\n</html>\n";
    return html.str();
}

}  // namespace rrcf
