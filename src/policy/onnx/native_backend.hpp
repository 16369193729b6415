#pragma once
// The native evaluator: a dense network (dense_network.hpp) run in float32,
// its matrix products on OpenBLAS (Debian's libopenblas), one batch at a time.
// It computes what the ONNX graph does, though not always to the last bit of
// OpenCV DNN's sums (docs/policies.md#backends says where the two may differ).
#include <memory>

#include "policy/onnx/dense_network.hpp"
#include "rrcf/inference.hpp"

namespace rrcf {

// With `runs_at_once` > 1 (copies run on several threads), OpenBLAS uses the
// caller's thread only, as the OpenCV backend does.
std::unique_ptr<InferenceBackend> open_native_backend(std::shared_ptr<const DenseNetwork> net, unsigned runs_at_once);

}  // namespace rrcf
