// PNG: the SVG picture drawn by librsvg onto a cairo image surface. A library
// from Debian rather than a rasterizer of our own: text shaping and
// antialiasing are its job, and it draws the SVG exactly as a browser would.
#include <cairo.h>
#include <librsvg/rsvg.h>

#include <memory>

#include "render/png_backend.hpp"
#include "rrcf/error.hpp"
#include "rrcf/render.hpp"

namespace rrcf {

namespace {

struct GObjectUnref {
    void operator()(RsvgHandle* h) const { g_object_unref(h); }
};
struct SurfaceDestroy {
    void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
};
struct CairoDestroy {
    void operator()(cairo_t* c) const { cairo_destroy(c); }
};

cairo_status_t append_bytes(void* out, const unsigned char* data, unsigned int length) {
    static_cast<std::string*>(out)->append(reinterpret_cast<const char*>(data), length);
    return CAIRO_STATUS_SUCCESS;
}

std::string png_of_svg(const std::string& svg, const std::string& source) {
    GError* error = nullptr;
    std::unique_ptr<RsvgHandle, GObjectUnref> handle(
        rsvg_handle_new_from_data(reinterpret_cast<const guint8*>(svg.data()), svg.size(), &error));
    const auto fail = [&](const std::string& what) {
        const std::string why = error ? std::string(": ") + error->message : std::string();
        if (error) g_error_free(error);
        throw Error(source, "cannot draw the PNG (" + what + why + ")", "draw it as .svg or .html instead");
    };
    if (!handle) fail("librsvg refused the picture");
    gdouble w = 0, h = 0;
    if (!rsvg_handle_get_intrinsic_size_in_pixels(handle.get(), &w, &h)) fail("the picture has no size");
    if (w < 1 || h < 1 || w * h > static_cast<double>(kMaxPngPixels))
        throw Error(source,
                    "the PNG would have " + std::to_string(static_cast<std::uint64_t>(w * h)) + " pixels, more than " +
                        std::to_string(kMaxPngPixels),
                    "draw fewer cells (render: grid and facets), or write .svg");
    std::unique_ptr<cairo_surface_t, SurfaceDestroy> surface(
        cairo_image_surface_create(CAIRO_FORMAT_ARGB32, static_cast<int>(w), static_cast<int>(h)));
    if (cairo_surface_status(surface.get()) != CAIRO_STATUS_SUCCESS) fail("no memory for the image");
    std::unique_ptr<cairo_t, CairoDestroy> cr(cairo_create(surface.get()));
    const RsvgRectangle viewport{0, 0, w, h};
    if (!rsvg_handle_render_document(handle.get(), cr.get(), &viewport, &error)) fail("librsvg could not draw it");
    std::string png;
    if (cairo_surface_write_to_png_stream(surface.get(), append_bytes, &png) != CAIRO_STATUS_SUCCESS)
        fail("cairo could not encode it");
    return png;
}

}  // namespace

const PngBackend& png_backend() {
    static const PngBackend backend{plugin_header<PngBackend>(), png_of_svg};
    return backend;
}

}  // namespace rrcf
