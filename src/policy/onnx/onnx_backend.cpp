// The ONNX backend linked in: the tests', and the rrcf-onnx module's own.
#include "policy/onnx_backend.hpp"

namespace rrcf {

std::unique_ptr<Policy> load_onnx_policy(const Spec& spec, const std::string& path,
                                         const PolicyOptions& options);  // onnx_policy.cpp
NetworkSummary describe_onnx(const Spec& spec, const std::string& path,
                             const PolicyOptions& options);  // onnx_policy.cpp

const OnnxBackend& onnx_backend() {
    static const OnnxBackend backend{plugin_header<OnnxBackend>(), load_onnx_policy, describe_onnx};
    return backend;
}

}  // namespace rrcf
