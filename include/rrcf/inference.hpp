#pragma once
// A network runtime behind one small interface, so another runtime (ONNX
// Runtime, TensorRT) can be added without touching the policy or the search.
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

namespace rrcf {

struct Tensor {
    std::vector<int> shape;
    std::vector<float> data;  // row-major
};

class InferenceBackend {
public:
    virtual ~InferenceBackend() = default;
    // Runs rows x width float32 inputs (row-major) and returns the chosen output.
    // Throws rrcf::Error on a runtime failure.
    // Not thread-safe: one thread runs a backend at a time.
    virtual Tensor run(const float* input, std::size_t rows, std::size_t width) = 0;
    // Another runtime instance of the same model (the bytes read at load, not the
    // file again), for a second thread; safe while another thread runs this one.
    virtual std::unique_ptr<InferenceBackend> copy() const = 0;
};

// OpenCV DNN, CPU backend. `input`/`output` are graph tensor names. With
// `runs_at_once` > 1 (copies run on several threads), every OpenCV run in the
// process uses its caller's thread only.
std::unique_ptr<InferenceBackend> open_opencv_backend(const std::string& path, const std::string& input,
                                                      const std::string& output, bool only_output,
                                                      unsigned runs_at_once = 1);

}  // namespace rrcf
