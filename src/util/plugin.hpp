#pragma once
// Backends that need a heavy library (OpenCV DNN for ONNX networks, librsvg for
// PNG pictures) are shared modules that the rrcf binary loads on first use:
// linked in, loading them took 45 of the 60 ms every start took, whether or not
// the command met a network or drew a PNG (docs/design.md, "Modules").
//
// A module NAME.so lies in lib/rrcf/ beside the binary or one directory up
// (build/lib/rrcf/ in the build tree, PREFIX/lib/rrcf/ installed) and exports
// `extern "C" const void* ENTRY()`, which returns its API: a struct of function
// pointers that begins with a PluginHeader. Tests link the backends instead.
#include <cstddef>
#include <string>

#include "rrcf/version.hpp"
#include "util/build_id.hpp"

namespace rrcf {

struct PluginHeader {
    const char* version;  // kVersion of the build the module comes from
    const char* build;    // its kBuildId: a hash of the headers and compiler settings (scripts/build-id.cmake)
    std::size_t size;     // sizeof its API struct
};

// The header of this build's API struct Api.
template <class Api>
constexpr PluginHeader plugin_header() {
    return {kVersion, kBuildId, sizeof(Api)};
}

// The API of module `name`, loaded once and never unloaded; thread-safe.
// Throws rrcf::Error naming the module's path when it is missing, is not a
// regular file, could have been put there by another user (it or a directory
// on its way from the binary's is owned by someone other than root and the
// binary's owner, or writable by everyone), does not load (a library of its
// own is missing), lacks `entry`, or comes from another build of rrcf; `what`
// says what needs it ("ONNX networks").
const void* load_plugin(const std::string& name, const char* entry, const std::string& what, std::size_t api_size);

template <class Api>
const Api& plugin_api(const std::string& name, const char* entry, const std::string& what) {
    return *static_cast<const Api*>(load_plugin(name, entry, what, sizeof(Api)));
}

}  // namespace rrcf
