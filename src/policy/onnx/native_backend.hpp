#pragma once
// The native evaluator: a dense network (dense_network.hpp) run in float32,
// its matrix products summed in one order per row (native_backend.cpp), one
// batch at a time.
// It computes what the ONNX graph does, though not always to the last bit of
// OpenCV DNN's sums (docs/policies.md#backends says where the two may differ).
#include <memory>

#include "policy/onnx/dense_network.hpp"
#include "rrcf/inference.hpp"

namespace rrcf {

// Each state's outputs are the same bits in any batch, at any place in it, on
// any x86-64 (`runs_at_once`: copies run on rrcf's own threads, one each).
std::unique_ptr<InferenceBackend> open_native_backend(std::shared_ptr<const DenseNetwork> net, unsigned runs_at_once);

}  // namespace rrcf
