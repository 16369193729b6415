#pragma once
// The PNG backend (render/png/, librsvg and cairo) behind one table of
// functions, so that the binary need not link librsvg: it loads the module
// rrcf-png at its first PNG (util/plugin.hpp); the tests link the backend.
#include <string>

#include "util/plugin.hpp"

namespace rrcf {

struct PngBackend {
    PluginHeader header;
    // The SVG drawn as PNG; throws rrcf::Error(source) as render_png.
    std::string (*draw)(const std::string& svg, const std::string& source);
};

// Defined twice, one per executable: render/png/rsvg_png.cpp (linked, in
// rrcf_render_png) and render/png_module.cpp (loaded). Throws rrcf::Error where
// the module cannot be loaded.
const PngBackend& png_backend();

}  // namespace rrcf
