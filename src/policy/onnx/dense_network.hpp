#pragma once
// A dense network: the chain of steps an ONNX graph computes from its input to
// one output, when every node on that path is a dense layer: Gemm or MatMul by
// a constant, Add/Sub/Mul/Div by a constant, Relu, LeakyRelu, Tanh, Sigmoid,
// Clip, and Identity/Flatten/Reshape that keep one row per state. What
// native_backend.hpp evaluates. Nodes off the path (another head) are ignored.
#include <cstddef>
#include <string>
#include <variant>
#include <vector>

#include "policy/onnx/onnx_model.hpp"

namespace rrcf {

struct DenseStep {
    enum class Op { gemm, add, subtract, subtract_from, multiply, divide, relu, leaky_relu, tanh, sigmoid, clip };
    Op op = Op::gemm;
    std::size_t in = 0, out = 0;  // values per row before and after
    // gemm: y = alpha * (x W) + beta * c, W `in` x `out` row-major (Gemm's transB undone at read).
    std::vector<float> weights;
    // gemm: c (`out` values, empty for none); add...divide: 1 value (broadcast) or `in`.
    std::vector<float> constant;
    float alpha = 1, beta = 1;  // gemm's scalars; leaky_relu: alpha is the slope; clip: [alpha, beta] = [min, max]
};

struct DenseNetwork {
    std::size_t inputs = 0;
    std::vector<DenseStep> steps;
    std::vector<int> row_shape;  // the output's shape per state: {} (a value), {actions} or {agents, actions}
};

// Why a graph is not dense: the first node on the path that is not a dense layer.
struct DenseRefusal {
    std::string node, op, why;
    std::string text() const { return "node '" + node + "' (" + op + ") " + why; }
};

// The path from graph input `input` (`width` values per state) to `output`.
std::variant<DenseNetwork, DenseRefusal> read_dense_network(const OnnxModelInfo& info, const std::string& input,
                                                            const std::string& output, std::size_t width);

}  // namespace rrcf
