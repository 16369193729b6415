#include "policy/onnx/dense_network.hpp"

#include <algorithm>
#include <functional>
#include <limits>
#include <map>
#include <numeric>
#include <optional>

namespace rrcf {

namespace {

struct Refused {
    DenseRefusal refusal;
};

[[noreturn]] void refuse(const OnnxNode& n, std::string why) { throw Refused{{n.name, n.op, std::move(why)}}; }

// The graph's constants (initializers and Constant nodes) and which node makes each tensor.
class Graph {
public:
    explicit Graph(const OnnxModelInfo& info) : info_(info) {
        for (const OnnxNode& n : info.nodes)
            for (const std::string& out : n.outputs) producer_[out] = &n;
    }

    bool is_constant(const std::string& tensor) const {
        if (info_.initializers.count(tensor)) return true;
        const auto it = producer_.find(tensor);
        return it != producer_.end() && it->second->op == "Constant";
    }

    // A constant's values, or the node refused for holding one rrcf cannot read.
    OnnxConstant constant(const OnnxNode& user, const std::string& tensor) const {
        std::optional<OnnxConstant> c;
        if (const auto it = info_.initializers.find(tensor); it != info_.initializers.end()) {
            c = read_onnx_constant(it->second);
        } else if (const auto* value = producer_.at(tensor)->attribute("value")) {
            c = read_onnx_constant(value->tensor);
        }
        if (!c) refuse(user, "takes constant '" + tensor + "', which is not a tensor of numbers");
        return *c;
    }

    // The nodes from `input` to `output`, in order: each takes exactly one computed tensor.
    std::vector<const OnnxNode*> path(const std::string& input, const std::string& output) const {
        std::vector<const OnnxNode*> nodes;
        for (std::string t = output; t != input;) {
            const auto it = producer_.find(t);
            if (it == producer_.end() || nodes.size() > info_.nodes.size())
                throw Refused{{output, "output", "is not computed from input '" + input + "' alone"}};
            const OnnxNode& n = *it->second;
            nodes.push_back(&n);
            std::vector<std::string> computed;
            for (const std::string& in : n.inputs)
                if (!in.empty() && !is_constant(in)) computed.push_back(in);
            if (computed.size() != 1)
                refuse(n, computed.empty() ? "computes a constant" : "combines several computed tensors");
            t = computed.front();
        }
        std::reverse(nodes.begin(), nodes.end());
        return nodes;
    }

private:
    const OnnxModelInfo& info_;
    std::map<std::string, const OnnxNode*> producer_;
};

// The chain being built: its steps and the shape of one state's row so far.
struct Chain {
    DenseNetwork net;
    std::vector<int> row;  // {width} until a Reshape to rank 2 or a value
    std::size_t width() const {
        return std::accumulate(row.begin(), row.end(), std::size_t{1},
                               [](std::size_t a, int d) { return a * static_cast<std::size_t>(d); });
    }
    void need_flat(const OnnxNode& n) const {
        if (row.size() > 1) refuse(n, "works on a row reshaped to rank " + std::to_string(row.size() + 1));
    }
};

std::int64_t int_attribute(const OnnxNode& n, const char* key, std::int64_t fallback) {
    const OnnxAttribute* a = n.attribute(key);
    return a && a->number ? static_cast<std::int64_t>(*a->number) : fallback;
}
float float_attribute(const OnnxNode& n, const char* key, float fallback) {
    const OnnxAttribute* a = n.attribute(key);
    return a && a->number ? static_cast<float>(*a->number) : fallback;
}

std::vector<float> floats(const OnnxConstant& c) { return {c.values.begin(), c.values.end()}; }

// A constant that broadcasts over rows: one value, or one per column ([w] or [1, w]).
std::vector<float> row_constant(const OnnxNode& n, const OnnxConstant& c, std::size_t w) {
    std::vector<std::int64_t> dims = c.dims;
    while (!dims.empty() && dims.front() == 1 && dims.size() > 1) dims.erase(dims.begin());
    const bool one = c.values.size() == 1 && c.dims.size() <= 2;
    const bool per_column = dims.size() == 1 && static_cast<std::size_t>(dims[0]) == w && c.dims.size() <= 2;
    if (!one && !per_column) refuse(n, "has a constant that does not broadcast as one value or one per column");
    return floats(c);
}

void read_matrix_product(const Graph& g, const OnnxNode& n, Chain& chain, bool gemm) {
    chain.need_flat(n);
    if (n.inputs.size() < 2 || g.is_constant(n.inputs[0])) refuse(n, "multiplies a constant by the state");
    if (gemm && int_attribute(n, "transA", 0)) refuse(n, "transposes the state (transA)");
    const OnnxConstant b = g.constant(n, n.inputs[1]);
    const bool transposed = gemm && int_attribute(n, "transB", 0);
    if (b.dims.size() != 2) refuse(n, "has a weight matrix of rank " + std::to_string(b.dims.size()));
    const auto in = static_cast<std::size_t>(b.dims[transposed ? 1 : 0]);
    const auto out = static_cast<std::size_t>(b.dims[transposed ? 0 : 1]);
    if (in != chain.width())
        refuse(n, "takes " + std::to_string(in) + " values per state, gets " + std::to_string(chain.width()));
    DenseStep s;
    s.in = in;
    s.out = out;
    s.weights.resize(in * out);
    for (std::size_t i = 0; i < in; ++i)
        for (std::size_t j = 0; j < out; ++j)
            s.weights[i * out + j] = static_cast<float>(b.values[transposed ? j * in + i : i * out + j]);
    if (gemm) {
        s.alpha = float_attribute(n, "alpha", 1.0f);
        s.beta = float_attribute(n, "beta", 1.0f);
        if (n.inputs.size() > 2 && !n.inputs[2].empty()) {
            s.constant = row_constant(n, g.constant(n, n.inputs[2]), out);
            if (s.constant.size() == 1) s.constant.assign(out, s.constant[0]);
        }
    }
    chain.net.steps.push_back(std::move(s));
    chain.row = {static_cast<int>(out)};
}

void read_elementwise(const Graph& g, const OnnxNode& n, Chain& chain) {
    chain.need_flat(n);
    if (n.inputs.size() != 2) refuse(n, "does not take two inputs");
    const bool constant_first = g.is_constant(n.inputs[0]);
    using Op = DenseStep::Op;
    static const std::map<std::string, std::pair<Op, Op>> ops = {{"Add", {Op::add, Op::add}},
                                                                 {"Sub", {Op::subtract, Op::subtract_from}},
                                                                 {"Mul", {Op::multiply, Op::multiply}},
                                                                 {"Div", {Op::divide, Op::divide}}};
    if (constant_first && n.op == "Div") refuse(n, "divides a constant by the state");
    DenseStep s;
    const auto& [op, reversed] = ops.at(n.op);
    s.op = constant_first ? reversed : op;
    s.in = s.out = chain.width();
    s.constant = row_constant(n, g.constant(n, n.inputs[constant_first ? 0 : 1]), s.in);
    // MatMul then Add (a bias): one product that starts from the bias, one pass less.
    std::vector<DenseStep>& steps = chain.net.steps;
    if (s.op == Op::add && !steps.empty() && steps.back().op == Op::gemm && steps.back().constant.empty()) {
        steps.back().constant = s.constant.size() == 1 ? std::vector<float>(s.in, s.constant[0]) : s.constant;
        steps.back().beta = 1;
        return;
    }
    steps.push_back(std::move(s));
}

// Clip's bounds: inputs since opset 11, attributes before; absent means unbounded.
float clip_bound(const Graph& g, const OnnxNode& n, std::size_t input, const char* attribute, float unbounded) {
    if (n.inputs.size() > input && !n.inputs[input].empty()) {
        const OnnxConstant c = g.constant(n, n.inputs[input]);
        if (c.values.size() != 1) refuse(n, std::string("has a ") + attribute + " that is not one value");
        return static_cast<float>(c.values[0]);
    }
    return float_attribute(n, attribute, unbounded);
}

void read_activation(const Graph& g, const OnnxNode& n, Chain& chain) {
    using Op = DenseStep::Op;
    static const std::map<std::string, Op> ops = {{"Relu", Op::relu},
                                                  {"LeakyRelu", Op::leaky_relu},
                                                  {"Tanh", Op::tanh},
                                                  {"Sigmoid", Op::sigmoid},
                                                  {"Clip", Op::clip}};
    DenseStep s;
    s.op = ops.at(n.op);
    s.in = s.out = chain.width();
    if (s.op == Op::leaky_relu) s.alpha = float_attribute(n, "alpha", 0.01f);
    if (s.op == Op::clip) {
        const float inf = std::numeric_limits<float>::infinity();
        s.alpha = clip_bound(g, n, 1, "min", -inf);
        s.beta = clip_bound(g, n, 2, "max", inf);
    }
    chain.net.steps.push_back(std::move(s));
}

// Flatten(axis 1) and Reshape to [N, ...]: one row per state, other shapes refused.
void read_shape(const Graph& g, const OnnxNode& n, Chain& chain) {
    if (n.op == "Identity") return;
    if (n.op == "Flatten") {
        const std::int64_t axis = int_attribute(n, "axis", 1);
        if (axis != 1 && !(axis == -1 && chain.row.size() == 1)) refuse(n, "flattens the batch axis");
        chain.row = {static_cast<int>(chain.width())};
        return;
    }
    if (n.inputs.size() < 2) refuse(n, "has no shape");
    const OnnxConstant shape = g.constant(n, n.inputs[1]);
    if (int_attribute(n, "allowzero", 0)) refuse(n, "sets allowzero");
    if (shape.values.empty() || (shape.values[0] != -1 && shape.values[0] != 0))
        refuse(n, "does not keep one row per state (the first dimension must be -1 or 0)");
    std::vector<int> row;
    std::size_t known = 1;
    int inferred = -1;
    for (std::size_t i = 1; i < shape.values.size(); ++i) {
        const double d = shape.values[i];
        if (d == -1 && inferred < 0 && shape.values[0] == 0) {
            inferred = static_cast<int>(row.size());
            row.push_back(1);
        } else if (d >= 1 && d <= 1 << 24 && known * static_cast<std::size_t>(d) <= chain.width()) {
            row.push_back(static_cast<int>(d));
            known *= static_cast<std::size_t>(d);
        } else {
            refuse(n, "has a shape rrcf cannot keep one row per state with");
        }
    }
    if (inferred >= 0 && known && chain.width() % known == 0)
        row[static_cast<std::size_t>(inferred)] = static_cast<int>(chain.width() / known);
    else if (known != chain.width())
        refuse(n, "reshapes " + std::to_string(chain.width()) + " values per state to " + std::to_string(known));
    chain.row = row;
}

using StepReader = std::function<void(const Graph&, const OnnxNode&, Chain&)>;

const std::map<std::string, StepReader>& step_readers() {
    static const std::map<std::string, StepReader> readers = {
        {"Gemm", [](const Graph& g, const OnnxNode& n, Chain& c) { read_matrix_product(g, n, c, true); }},
        {"MatMul", [](const Graph& g, const OnnxNode& n, Chain& c) { read_matrix_product(g, n, c, false); }},
        {"Add", read_elementwise},
        {"Sub", read_elementwise},
        {"Mul", read_elementwise},
        {"Div", read_elementwise},
        {"Relu", read_activation},
        {"LeakyRelu", read_activation},
        {"Tanh", read_activation},
        {"Sigmoid", read_activation},
        {"Clip", read_activation},
        {"Identity", read_shape},
        {"Flatten", read_shape},
        {"Reshape", read_shape}};
    return readers;
}

}  // namespace

std::variant<DenseNetwork, DenseRefusal> read_dense_network(const OnnxModelInfo& info, const std::string& input,
                                                            const std::string& output, std::size_t width) {
    try {
        const Graph graph(info);
        Chain chain;
        chain.net.inputs = width;
        chain.row = {static_cast<int>(width)};
        for (const OnnxNode* n : graph.path(input, output)) {
            const auto reader = step_readers().find(n->op);
            if (reader == step_readers().end()) refuse(*n, "is not a dense layer");
            reader->second(graph, *n, chain);
        }
        chain.net.row_shape = chain.row;
        return chain.net;
    } catch (const Refused& r) {
        return r.refusal;
    }
}

}  // namespace rrcf
