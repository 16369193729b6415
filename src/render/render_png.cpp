// PNG pictures through the PNG backend (render/png_backend.hpp), and the
// choice of a picture's format by its file name.
#include <filesystem>

#include "render/picture.hpp"
#include "render/png_backend.hpp"
#include "rrcf/error.hpp"
#include "rrcf/render.hpp"

namespace rrcf {

std::string picture::png_of_svg(const std::string& svg, const std::string& source) {
    return png_backend().draw(svg, source);
}

namespace {

// The same drawing at `scale` times its size: the root element's width and
// height scaled, its viewBox kept (so librsvg draws the same picture bigger).
std::string scaled(std::string svg, double scale) {
    if (scale == 1) return svg;
    const std::size_t end = svg.find('>');
    for (const char* attribute : {" width=\"", " height=\""}) {
        const std::size_t at = svg.find(attribute);
        if (at == std::string::npos || at > end) continue;
        const std::size_t from = at + std::string(attribute).size(), to = svg.find('"', from);
        const double value = std::stod(svg.substr(from, to - from)) * scale;
        svg.replace(from, to - from, std::to_string(static_cast<long>(value + 0.5)));
    }
    return svg;
}

}  // namespace

std::string render_png(const Spec& spec, const std::string& report_json, const RenderOptions& options,
                       const std::string& source) {
    return picture::png_of_svg(scaled(render_svg(spec, report_json, options, source), options.scale), source);
}

std::string render_picture(PictureFormat format, const Spec& spec, const std::string& report_json,
                           const RenderOptions& options, const std::string& source) {
    switch (format) {
        case PictureFormat::svg: return render_svg(spec, report_json, options, source);
        case PictureFormat::html: return render_html(spec, report_json, options, source);
        case PictureFormat::png: return render_png(spec, report_json, options, source);
    }
    return {};
}

PictureFormat picture_format_of(const std::string& path, const std::string& flag) {
    const std::string ext = std::filesystem::path(path).extension().string();
    if (const auto f = from_name<PictureFormat>(ext.empty() ? ext : ext.substr(1))) {
        if (*f == PictureFormat::png) png_backend();  // a missing module stops the command before its work
        return *f;
    }
    throw Error(flag,
                "'" + path + "' has " + (ext.empty() ? "no extension" : "the extension " + ext) + ", not a picture's",
                "name it .svg, .html or .png");
}

}  // namespace rrcf
