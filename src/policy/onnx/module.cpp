// The entry of the module rrcf-onnx, which the binary loads (util/plugin.hpp).
#include "policy/onnx_backend.hpp"

extern "C" __attribute__((visibility("default"))) const void* rrcf_onnx_api() { return &rrcf::onnx_backend(); }
