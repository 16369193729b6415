// The native evaluator: the dense graph read from ONNX files, its arithmetic
// against a plain double-precision evaluation of each step, and its outputs
// against OpenCV DNN's on the fixture and shipped networks.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "policy/onnx/dense_network.hpp"
#include "policy/onnx/native_backend.hpp"
#include "policy/onnx/network_bounds.hpp"
#include "policy/onnx/onnx_model.hpp"
#include "util/files.hpp"

using namespace rrcf;

namespace {

const std::string kSource = RRCF_SOURCE_DIR;

std::variant<DenseNetwork, DenseRefusal> dense(const std::string& path, std::size_t width) {
    const OnnxModelInfo info = read_onnx_info(files::read(path, ""), path);
    return read_dense_network(info, info.inputs.front().name, info.outputs.front().name, width);
}

std::string refusal(const std::string& path, std::size_t width) {
    const auto d = dense(path, width);
    return std::holds_alternative<DenseRefusal>(d) ? std::get<DenseRefusal>(d).text() : "";
}

// What each step computes, in double precision, written from the ONNX operator definitions.
std::vector<double> reference(const DenseNetwork& net, std::vector<double> x, std::size_t rows) {
    using Op = DenseStep::Op;
    for (const DenseStep& s : net.steps) {
        std::vector<double> y(rows * s.out);
        for (std::size_t r = 0; r < rows; ++r)
            for (std::size_t j = 0; j < s.out; ++j) {
                const double v = s.op == Op::gemm ? 0 : x[r * s.in + j];
                const double c = s.constant.empty() ? 0 : s.constant[s.constant.size() == 1 ? 0 : j];
                double& out = y[r * s.out + j];
                switch (s.op) {
                    case Op::gemm: {
                        double sum = 0;
                        for (std::size_t i = 0; i < s.in; ++i) sum += x[r * s.in + i] * s.weights[i * s.out + j];
                        out = s.alpha * sum + s.beta * c;
                        break;
                    }
                    case Op::add: out = v + c; break;
                    case Op::subtract: out = v - c; break;
                    case Op::subtract_from: out = c - v; break;
                    case Op::multiply: out = v * c; break;
                    case Op::divide: out = v / c; break;
                    case Op::relu: out = std::max(v, 0.0); break;
                    case Op::leaky_relu: out = v < 0 ? s.alpha * v : v; break;
                    case Op::tanh: out = std::tanh(v); break;
                    case Op::sigmoid: out = 1 / (1 + std::exp(-v)); break;
                    case Op::clip: out = std::min(std::max(v, double{s.alpha}), double{s.beta}); break;
                }
            }
        x = std::move(y);
    }
    return x;
}

DenseStep random_step(std::mt19937& rng, std::size_t width) {
    using Op = DenseStep::Op;
    std::uniform_real_distribution<float> value(-2, 2);
    std::uniform_int_distribution<int> op(0, 10), size(1, 9);
    DenseStep s;
    s.op = static_cast<Op>(op(rng));
    s.in = s.out = width;
    if (s.op == Op::gemm) {
        s.out = static_cast<std::size_t>(size(rng));
        for (std::size_t i = 0; i < s.in * s.out; ++i) s.weights.push_back(value(rng));
        if (rng() % 2) s.constant.assign(s.out, value(rng));
        s.alpha = value(rng);
        s.beta = value(rng);
    } else if (s.op <= Op::divide) {
        const std::size_t n = rng() % 2 ? 1 : width;
        for (std::size_t i = 0; i < n; ++i)
            s.constant.push_back(s.op == Op::divide ? 0.5f + std::abs(value(rng)) : value(rng));
    } else if (s.op == Op::leaky_relu) {
        s.alpha = rng() % 2 ? 0.1f : -0.5f;  // a negative slope too: not monotone
    } else if (s.op == Op::clip) {
        s.alpha = -0.5f;
        s.beta = 0.75f;
    }
    return s;
}

}  // namespace

TEST_CASE("the native evaluator computes each step as its definition, in float32", "[native]") {
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> value(-3, 3);
    int gemms = 0, sparse_products = 0;  // a one-hot input into a product: what the sparse path computes
    for (int trial = 0; trial < 300; ++trial) {
        auto net = std::make_shared<DenseNetwork>();
        const bool one_hot = trial % 2;  // rows of zeros but one value, 16 to 47 wide: the sparse product
        net->inputs = one_hot ? 16 + rng() % 32 : 1 + rng() % 6;
        std::size_t width = net->inputs;
        for (int k = 0, steps = 1 + static_cast<int>(rng() % 6); k < steps; ++k) {
            net->steps.push_back(random_step(rng, width));
            while (one_hot && k == 0 && net->steps.back().op != DenseStep::Op::gemm)  // a one-hot input's product
                net->steps.back() = random_step(rng, width);
            width = net->steps.back().out;
            gemms += net->steps.back().op == DenseStep::Op::gemm;
            sparse_products += one_hot && k == 0 && net->steps.back().op == DenseStep::Op::gemm;
        }
        net->row_shape = {static_cast<int>(width)};
        const std::size_t rows = 1 + rng() % 300;  // past one chunk of rows at times
        std::vector<float> input(rows * net->inputs);
        for (std::size_t r = 0; r < rows; ++r)
            for (std::size_t i = 0; i < net->inputs; ++i) input[r * net->inputs + i] = one_hot ? 0.0f : value(rng);
        if (one_hot)
            for (std::size_t r = 0; r < rows; ++r) input[r * net->inputs + rng() % net->inputs] = value(rng);
        const Tensor t = open_native_backend(net, 1)->run(input.data(), rows, net->inputs);
        REQUIRE(t.shape == std::vector<int>{static_cast<int>(rows), static_cast<int>(width)});
        const std::vector<double> want = reference(*net, {input.begin(), input.end()}, rows);
        for (std::size_t i = 0; i < want.size(); ++i) REQUIRE(t.data[i] == Approx(want[i]).margin(1e-4).epsilon(1e-4));
    }
    CHECK(gemms > 100);
    CHECK(sparse_products == 150);
}

TEST_CASE("a state's outputs are the same bits in any batch, at any place in it", "[native]") {
    // A near-tie must take one action whichever engine, batch size or order
    // asked it: the products sum each row in one order, tiled or not.
    std::mt19937 rng(12);
    std::uniform_real_distribution<float> value(-3, 3);
    for (int trial = 0; trial < 60; ++trial) {
        auto net = std::make_shared<DenseNetwork>();
        net->inputs = 1 + rng() % 40;
        std::size_t width = net->inputs;
        for (int k = 0; k < 3; ++k) {
            DenseStep s;
            s.in = width;
            s.out = std::vector<std::size_t>{3, 16, 20, 37, 64}[rng() % 5];
            for (std::size_t i = 0; i < s.in * s.out; ++i) s.weights.push_back(value(rng));
            s.constant.assign(s.out, value(rng));
            net->steps.push_back(s);
            width = s.out;
            DenseStep act;
            act.op = DenseStep::Op::tanh;
            act.in = act.out = width;
            net->steps.push_back(act);
        }
        net->row_shape = {static_cast<int>(width)};
        const std::size_t rows = 1 + rng() % 300;
        std::vector<float> input(rows * net->inputs);
        for (float& v : input) v = value(rng);
        const auto backend = open_native_backend(net, 1);
        const Tensor all = backend->run(input.data(), rows, net->inputs);
        std::vector<std::size_t> order(rows);
        for (std::size_t r = 0; r < rows; ++r) order[r] = r;
        std::shuffle(order.begin(), order.end(), rng);
        std::vector<float> shuffled;
        for (std::size_t r : order)
            shuffled.insert(shuffled.end(), input.begin() + r * net->inputs, input.begin() + (r + 1) * net->inputs);
        const Tensor again = backend->run(shuffled.data(), rows, net->inputs);
        for (std::size_t k = 0; k < rows; ++k) {
            const std::size_t r = order[k];
            const Tensor alone = backend->run(input.data() + r * net->inputs, 1, net->inputs);
            for (std::size_t j = 0; j < width; ++j) {
                REQUIRE(std::memcmp(&alone.data[j], &all.data[r * width + j], sizeof(float)) == 0);
                REQUIRE(std::memcmp(&again.data[k * width + j], &all.data[r * width + j], sizeof(float)) == 0);
            }
        }
    }
}

TEST_CASE("an infinite weight times a zero input is NaN, as in the dense product, also for one-hot inputs",
          "[native]") {
    auto net = std::make_shared<DenseNetwork>();
    net->inputs = 32;
    DenseStep s;
    s.in = 32;
    s.out = 2;
    s.weights.assign(64, 1.0f);
    s.weights[2 * 5] = std::numeric_limits<float>::infinity();  // input 5 to output 0
    net->steps = {s};
    net->row_shape = {2};
    std::vector<float> one_hot(32, 0.0f);
    one_hot[0] = 1;
    const Tensor t = open_native_backend(net, 1)->run(one_hot.data(), 1, 32);
    CHECK(std::isnan(t.data[0]));
    CHECK(t.data[1] == 1.0f);
}

TEST_CASE("a NaN stays a NaN through every activation, so that it is refused as under OpenCV", "[native]") {
    using Op = DenseStep::Op;
    for (Op op : {Op::relu, Op::leaky_relu, Op::tanh, Op::sigmoid, Op::clip}) {
        auto net = std::make_shared<DenseNetwork>();
        net->inputs = 1;
        DenseStep s;
        s.op = op;
        s.in = s.out = 1;
        s.alpha = -1;
        s.beta = 1;
        net->steps = {s};
        net->row_shape = {1};
        const float nan = std::nanf("");
        CHECK(std::isnan(open_native_backend(net, 1)->run(&nan, 1, 1).data[0]));
    }
}

TEST_CASE("dense graphs are read from ONNX files, other nodes refused by name", "[native]") {
    const std::string fx = kSource + "/tests/fixtures/onnx/";
    const auto factors = dense(fx + "factors.onnx", 3);
    REQUIRE(std::holds_alternative<DenseNetwork>(factors));
    REQUIRE(std::get<DenseNetwork>(factors).steps.size() == 1);  // MatMul, then Add as its bias
    CHECK(std::get<DenseNetwork>(factors).steps[0].constant.size() == 4);
    const auto joint = dense(kSource + "/policies/tag-4x4/joint.onnx", 4);
    REQUIRE(std::holds_alternative<DenseNetwork>(joint));
    CHECK(std::get<DenseNetwork>(joint).row_shape == std::vector<int>{2, 5});  // Reshape to [N, agents, actions]
    CHECK(refusal(fx + "unsupported.onnx", 3) == "node 'frob' (FrobnicateOp) is not a dense layer");
    CHECK_THAT(refusal(fx + "nan.onnx", 3), Catch::Contains("(Abs) is not a dense layer"));
    CHECK_THAT(refusal(fx + "factors.onnx", 4), Catch::Contains("takes 3 values per state, gets 4"));
}

TEST_CASE("the native evaluator and OpenCV DNN give the same outputs on the shipped networks", "[native]") {
    struct Case {
        std::string path;
        std::size_t width;
    };
    const std::vector<Case> cases = {
        {"/policies/taxi-v3/mlp-100.onnx", 500},   {"/policies/taxi-v3/mlp-0.onnx", 500},
        {"/policies/tag-4x4/joint.onnx", 4},       {"/tests/fixtures/onnx/factors.onnx", 3},
        {"/tests/fixtures/onnx/template.onnx", 6}, {"/tests/fixtures/onnx/diagonal.onnx", 2}};
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> value(-1, 1);
    for (const Case& c : cases) {
        INFO(c.path);
        const std::string path = kSource + c.path;
        const OnnxModelInfo info = read_onnx_info(files::read(path, ""), path);
        auto d = read_dense_network(info, info.inputs.front().name, info.outputs.front().name, c.width);
        REQUIRE(std::holds_alternative<DenseNetwork>(d));
        auto native = open_native_backend(std::make_shared<const DenseNetwork>(std::get<DenseNetwork>(d)), 1);
        auto opencv = open_opencv_backend(path, info.inputs.front().name, info.outputs.front().name, true);
        const std::size_t rows = 37;
        std::vector<float> input(rows * c.width);
        for (float& v : input) v = value(rng);
        const Tensor a = native->run(input.data(), rows, c.width), b = opencv->run(input.data(), rows, c.width);
        REQUIRE(a.shape == b.shape);
        for (std::size_t i = 0; i < a.data.size(); ++i) CHECK(a.data[i] == Approx(b.data[i]).margin(1e-5));
    }
}

namespace {

// Every input vector of a box whose intervals run over whole numbers (lo..hi).
std::vector<std::vector<float>> lattice(const std::vector<Interval>& box) {
    std::vector<std::vector<float>> points{{}};
    for (const Interval& v : box) {
        std::vector<std::vector<float>> next;
        for (const auto& p : points)
            for (double x = v.lo; x <= v.hi; ++x) {
                next.push_back(p);
                next.back().push_back(static_cast<float>(x));
            }
        points = std::move(next);
    }
    return points;
}

}  // namespace

TEST_CASE("a network's bounds over a box hold every float32 output in it, and a certified action is every one's",
          "[native][bounds]") {
    std::mt19937 rng(29);
    int certified = 0, boxes = 0, points_checked = 0;
    for (int trial = 0; trial < 400; ++trial) {
        auto net = std::make_shared<DenseNetwork>();
        net->inputs = 1 + rng() % 3;
        std::size_t width = net->inputs;
        for (int k = 0, steps = 1 + static_cast<int>(rng() % 5); k < steps; ++k) {
            net->steps.push_back(random_step(rng, width));
            width = net->steps.back().out;
        }
        net->row_shape = {static_cast<int>(width)};
        std::vector<Interval> box;
        for (std::size_t i = 0; i < net->inputs; ++i) {
            const double lo = static_cast<double>(static_cast<int>(rng() % 7) - 3);
            box.push_back({lo, lo + (trial % 3 == 0 ? 0 : static_cast<double>(rng() % 3))});  // a third: single points
        }
        const std::vector<Interval> bounds = output_bounds(*net, box);
        REQUIRE(bounds.size() == width);
        const auto action = certified_argmax(bounds);
        ++boxes;
        certified += action.has_value();
        auto backend = open_native_backend(net, 1);
        for (const std::vector<float>& p : lattice(box)) {
            const Tensor t = backend->run(p.data(), 1, p.size());
            for (std::size_t j = 0; j < width; ++j) {
                INFO("trial " << trial << " output " << j);
                REQUIRE(t.data[j] >= bounds[j].lo);
                REQUIRE(t.data[j] <= bounds[j].hi);
            }
            if (action) REQUIRE(static_cast<std::size_t>(std::max_element(t.data.begin(), t.data.end()) - t.data.begin()) == *action);
            ++points_checked;
        }
    }
    CHECK(certified > boxes / 5);  // the bounds prove something, not only hold
    CHECK(points_checked > 1000);
}

TEST_CASE("the bounds of single Taxi states hold OpenCV DNN's outputs and certify its actions", "[native][bounds]") {
    const std::string path = kSource + "/policies/taxi-v3/mlp-100.onnx";
    const OnnxModelInfo info = read_onnx_info(files::read(path, ""), path);
    const DenseNetwork net = std::get<DenseNetwork>(read_dense_network(info, "obs", "logits", 500));
    auto opencv = open_opencv_backend(path, "obs", "logits", true);
    std::vector<float> rows(500 * 500, 0.0f);
    for (std::size_t s = 0; s < 500; ++s) rows[s * 500 + s] = 1;
    const Tensor out = opencv->run(rows.data(), 500, 500);
    int certified = 0;
    for (std::size_t s = 0; s < 500; ++s) {
        std::vector<Interval> box(500, Interval{0, 0});
        box[s] = {1, 1};
        const std::vector<Interval> b = output_bounds(net, box);
        const float* q = out.data.data() + s * 6;
        for (std::size_t a = 0; a < 6; ++a) {
            REQUIRE(q[a] >= b[a].lo);
            REQUIRE(q[a] <= b[a].hi);
        }
        if (const auto action = certified_argmax(b)) {
            REQUIRE(*action == static_cast<std::size_t>(std::max_element(q, q + 6) - q));
            ++certified;
        }
    }
    CHECK(certified == 500);  // a point's bounds are tight: every state's action proven
}
