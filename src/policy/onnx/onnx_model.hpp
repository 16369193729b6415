#pragma once
// What rrcf needs to know of an ONNX file before running it: the graph's real
// inputs and outputs (names, element types, shapes) and its operators.
//
// Read straight from the protobuf wire format (a few dozen lines): the only
// C++ ONNX parsers on Debian come with runtimes or a protobuf code generator,
// and OpenCV DNN does not expose input names, types or shapes.
#include <cstdint>
#include <string>
#include <vector>

namespace rrcf {

struct OnnxTensorInfo {
    std::string name;
    int elem_type = 0;                // ONNX TensorProto.DataType: 1 float, 6 int32, 7 int64, 11 double
    std::vector<std::int64_t> shape;  // -1 for a symbolic or unknown dimension
};

struct OnnxModelInfo {
    std::vector<OnnxTensorInfo> inputs;  // graph inputs that are not initializers
    std::vector<OnnxTensorInfo> outputs;
    std::vector<std::pair<std::string, std::string>> nodes;  // (node name, op type)
};

// Throws rrcf::Error(path, ...) when the bytes are not an ONNX model.
OnnxModelInfo read_onnx_info(const std::string& bytes, const std::string& path);

const char* onnx_type_name(int elem_type);
std::string shape_text(const std::vector<std::int64_t>& shape);

}  // namespace rrcf
