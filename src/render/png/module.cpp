// The entry of the module rrcf-png, which the binary loads (util/plugin.hpp).
#include "render/png_backend.hpp"

extern "C" __attribute__((visibility("default"))) const void* rrcf_png_api() { return &rrcf::png_backend(); }
