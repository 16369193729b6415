#pragma once
// The ONNX backend (src/policy/onnx/, OpenCV DNN) behind one table of
// functions, so that the binary need not link OpenCV: it loads the module
// rrcf-onnx at its first network (util/plugin.hpp); the tests link the backend.
#include <memory>
#include <string>

#include "rrcf/network.hpp"
#include "rrcf/policy.hpp"
#include "rrcf/policy_options.hpp"
#include "rrcf/spec.hpp"
#include "util/plugin.hpp"

namespace rrcf {

struct OnnxBackend {
    PluginHeader header;
    std::unique_ptr<Policy> (*load)(const Spec& spec, const std::string& path, const PolicyOptions& options);
    NetworkSummary (*describe)(const Spec& spec, const std::string& path, const PolicyOptions& options);
};

// Defined twice, one per executable: policy/onnx/onnx_backend.cpp (linked, in
// rrcf_policy_onnx) and policy/onnx_module.cpp (loaded). Throws rrcf::Error
// where the module cannot be loaded.
const OnnxBackend& onnx_backend();

}  // namespace rrcf
