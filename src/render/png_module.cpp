// The PNG backend loaded: the module rrcf-png, at the first PNG.
#include "render/png_backend.hpp"

namespace rrcf {

const PngBackend& png_backend() {
    static const PngBackend& backend = plugin_api<PngBackend>("rrcf-png", "rrcf_png_api", "PNG pictures");
    return backend;
}

}  // namespace rrcf
