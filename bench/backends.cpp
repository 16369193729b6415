// The network runtimes alone: OpenCV DNN and the native evaluator running one
// model on every state of a spec, encoded as rrcf feeds it, `batch` states a
// call, each on one thread; no cache, no argmax, no search. The inputs are
// encoded once before timing; each runtime is planned on the batch shape first.
// Usage: rrcf_bench_backends SPEC MODEL [BATCH] [REPEATS]
//   Prints "opencv SECONDS" and "native SECONDS" (medians, the runs interleaved)
//   and the largest difference between the two runtimes' outputs.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <variant>

#include "policy/onnx/dense_network.hpp"
#include "policy/onnx/native_backend.hpp"
#include "policy/onnx/onnx_model.hpp"
#include "rrcf/error.hpp"
#include "rrcf/network.hpp"
#include "rrcf/policy_options.hpp"
#include "rrcf/spec.hpp"
#include "util/files.hpp"

namespace rrcf {
NetworkSummary describe_onnx(const Spec& spec, const std::string& path, const PolicyOptions& options);
}

using namespace rrcf;

namespace {

double seconds(InferenceBackend& b, const std::vector<float>& rows, std::size_t states, std::size_t width,
               std::size_t batch, std::vector<float>* out) {
    const auto t0 = std::chrono::steady_clock::now();
    for (std::size_t first = 0; first < states; first += batch) {
        const std::size_t n = std::min(batch, states - first);
        const Tensor t = b.run(rows.data() + first * width, n, width);
        if (out) out->insert(out->end(), t.data.begin(), t.data.end());
    }
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) try {
    if (argc < 3) {
        std::fprintf(stderr, "usage: %s SPEC MODEL [BATCH] [REPEATS]\n", argv[0]);
        return 2;
    }
    const Spec spec = load_spec(argv[1]);
    const std::string model = argv[2];
    const std::size_t batch = argc > 3 ? std::stoul(argv[3]) : 1024;
    const int repeats = argc > 4 ? std::stoi(argv[4]) : 5;
    const NetworkSummary net = describe_onnx(spec, model, {});
    const std::size_t width = net.encoding_size, states = static_cast<std::size_t>(spec.space.size);
    std::vector<float> rows(states * width);
    for (std::size_t s = 0; s < states; ++s) encode(net.observation, spec.space, s, rows.data() + s * width);

    const OnnxModelInfo info = read_onnx_info(files::read(model, ""), model);
    auto dense = read_dense_network(info, net.input, net.output, width);
    if (!std::holds_alternative<DenseNetwork>(dense)) throw Error(model, std::get<DenseRefusal>(dense).text());
    auto native = open_native_backend(std::make_shared<const DenseNetwork>(std::get<DenseNetwork>(dense)), 2);
    auto opencv = open_opencv_backend(model, net.input, net.output, info.outputs.size() == 1, 2);  // one thread each
    std::vector<float> a, b;
    seconds(*opencv, rows, states, width, batch, &a);  // plans every batch shape, and the outputs compared
    seconds(*native, rows, states, width, batch, &b);
    std::vector<double> t_cv, t_native;
    for (int r = 0; r < repeats; ++r) {
        t_cv.push_back(seconds(*opencv, rows, states, width, batch, nullptr));
        t_native.push_back(seconds(*native, rows, states, width, batch, nullptr));
    }
    double diff = 0;
    for (std::size_t i = 0; i < a.size() && i < b.size(); ++i) diff = std::max(diff, double{std::abs(a[i] - b[i])});
    std::printf("opencv %.9f\nnative %.9f\nmax_difference %.3g\n", median(t_cv), median(t_native), diff);
    return 0;
} catch (const Error& e) {
    std::fprintf(stderr, "%s\n", e.one_line().c_str());
    return 2;
}
