// rrcf compare --render: every seed under every policy, side by side. As one
// HTML page (a row of figures per seed), or as one SVG whose rows are the
// seeds and columns the policies, each cell the explanation's own SVG nested
// at its place (so PNG, through librsvg, too).
#include <algorithm>
#include <sstream>

#include "render/picture.hpp"
#include "render/text_metrics.hpp"
#include "rrcf/error.hpp"
#include "rrcf/render.hpp"

namespace rrcf {

namespace {

using picture::escape;

constexpr int kMargin = 16, kGap = 16, kTitleSize = 18, kHeadSize = 14, kLine = 22;

// The root element's width or height of an SVG rrcf drew.
int root_size(const std::string& svg, const char* attribute) {
    const std::size_t at = svg.find(attribute), from = at + std::string(attribute).size();
    return std::stoi(svg.substr(from, svg.find('"', from) - from));
}

// Columns as wide as their widest picture, rows as tall as theirs, so that
// each policy's pictures line up under its name.
std::string comparison_svg(const Spec& spec, const std::vector<std::string>& names,
                           const std::vector<std::vector<std::string>>& reports, const std::string& source) {
    std::string title = spec.name + ": ";
    for (std::size_t p = 0; p < names.size(); ++p) title += (p ? ", " : "") + names[p];
    std::vector<std::vector<std::string>> pictures;
    std::vector<int> column_w(names.size(), 0);
    for (const std::vector<std::string>& row : reports) {
        if (row.empty()) continue;
        pictures.emplace_back();
        for (std::size_t p = 0; p < row.size(); ++p) {
            pictures.back().push_back(render_svg(spec, row[p], {}, source));
            column_w[p] = std::max({column_w[p], root_size(pictures.back().back(), " width=\""),
                                    static_cast<int>(picture::text_width(names[p], kHeadSize))});
        }
    }
    std::ostringstream body;
    int y = kMargin + kLine + 8, width = kMargin + static_cast<int>(picture::text_width(title, kTitleSize, true));
    std::size_t r = 0;
    for (const std::vector<std::string>& row : reports) {
        if (row.empty()) continue;
        const picture::Picture first = picture::read(spec, row.front(), source, false);
        body << "<text class=\"seed-heading\" x=\"" << kMargin << "\" y=\"" << (y += kLine) - 6 << "\" font-size=\""
             << kHeadSize << "\" font-weight=\"bold\">" << escape(state_text(spec.space, first.seed)) << "</text>\n";
        int x = kMargin, row_h = 0;
        for (std::size_t p = 0; p < pictures[r].size(); ++p) {
            const std::string& one = pictures[r][p];
            body << "<text class=\"policy-name\" x=\"" << x << "\" y=\"" << y + kLine - 6 << "\" font-size=\""
                 << kHeadSize << "\">" << escape(names[p]) << "</text>\n"
                 << "<svg x=\"" << x << "\" y=\"" << y + kLine << "\"" << one.substr(4);
            x += column_w[p] + kGap;
            row_h = std::max(row_h, root_size(one, " height=\""));
        }
        width = std::max(width, x - kGap + kMargin);
        y += kLine + row_h + kGap;
        ++r;
    }
    std::ostringstream svg;
    svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << y + kMargin
        << "\" viewBox=\"0 0 " << width << " " << y + kMargin
        << "\" font-family=\"DejaVu Sans, Verdana, sans-serif\">\n<rect class=\"background\" x=\"0\" y=\"0\" width=\""
        << width << "\" height=\"" << y + kMargin << "\" fill=\"#FFFFFF\"/>\n<text class=\"title\" x=\"" << kMargin
        << "\" y=\"" << kMargin + kLine - 4 << "\" font-size=\"" << kTitleSize << "\" font-weight=\"bold\">"
        << escape(title) << "</text>\n"
        << body.str() << "</svg>\n";
    return svg.str();
}

std::string comparison_html(const Spec& spec, const std::vector<std::string>& names,
                            const std::vector<std::vector<std::string>>& reports, const std::string& source) {
    std::ostringstream html;
    html << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>rrcf compare: "
         << escape(spec.name) << "</title>\n<style>\nbody { font-family: sans-serif; margin: 24px; color: #222222; }\n"
         << ".row { display: flex; flex-wrap: wrap; gap: 16px; align-items: flex-start; }\n"
         << "figure { margin: 0; } figcaption { font-weight: bold; margin-bottom: 4px; }\n</style>\n</head>\n<body>\n"
         << "<h1>" << escape(spec.name) << ": ";
    for (std::size_t p = 0; p < names.size(); ++p) html << (p ? ", " : "") << escape(names[p]);
    html << "</h1>\n";
    for (const std::vector<std::string>& row : reports) {
        if (row.empty()) continue;
        const picture::Picture first = picture::read(spec, row.front(), source, false);
        html << "<h2>" << escape(state_text(spec.space, first.seed)) << "</h2>\n<div class=\"row\">\n";
        for (std::size_t p = 0; p < row.size(); ++p)
            html << "<figure><figcaption>" << escape(names[p]) << "</figcaption>\n"
                 << render_svg(spec, row[p], {}, source) << "</figure>\n";
        html << "</div>\n";
    }
    html << "</body>\n</html>\n";
    return html.str();
}


}  // namespace

std::string render_comparison(PictureFormat format, const Spec& spec, const std::vector<std::string>& names,
                              const std::vector<std::vector<std::string>>& reports, const std::string& source) {
    switch (format) {
        case PictureFormat::html: return comparison_html(spec, names, reports, source);
        case PictureFormat::svg: return comparison_svg(spec, names, reports, source);
        case PictureFormat::png: return picture::png_of_svg(comparison_svg(spec, names, reports, source), source);
    }
    return {};
}

}  // namespace rrcf
