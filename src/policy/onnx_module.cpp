// The ONNX backend loaded: the module rrcf-onnx, at the first network.
#include "policy/onnx_backend.hpp"

namespace rrcf {

const OnnxBackend& onnx_backend() {
    static const OnnxBackend& backend = plugin_api<OnnxBackend>("rrcf-onnx", "rrcf_onnx_api", "ONNX networks");
    return backend;
}

}  // namespace rrcf
