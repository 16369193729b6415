// libFuzzer target: the ONNX protobuf inspector (what rrcf reads of a model,
// and the tensor checks made before OpenCV sees it) on arbitrary bytes.
#include <string>

#include "fuzz_common.hpp"
#include "policy/onnx/dense_network.hpp"
#include "policy/onnx/onnx_model.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    try {
        const rrcf::OnnxModelInfo info =
            rrcf::read_onnx_info(std::string(reinterpret_cast<const char*>(data), size), "fuzz.onnx");
        for (const rrcf::OnnxTensorInfo& t : info.inputs) (void)rrcf::shape_text(t.shape);
        // the native evaluator's reading of the graph: a refusal or a chain, never a crash
        const auto& in = info.inputs.front().shape;
        const std::size_t width = !in.empty() && in.back() > 0 && in.back() <= 4096 ? in.back() : 4;
        (void)rrcf::read_dense_network(info, info.inputs.front().name, info.outputs.front().name, width);
    } catch (const rrcf::Error& e) {
        fuzz_last_error() = e.one_line();
    }
    return 0;
}
