#pragma once
// What rrcf needs to know of an ONNX file before running it: the graph's real
// inputs and outputs (names, element types, shapes), its nodes (operators,
// tensors in and out, attributes) and its constant tensors, whose values
// read_onnx_constant decodes (the native evaluator's weights).
//
// Read straight from the protobuf wire format (a few dozen lines): the only
// C++ ONNX parsers on Debian come with runtimes or a protobuf code generator,
// and OpenCV DNN does not expose input names, types or shapes.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace rrcf {

struct OnnxTensorInfo {
    std::string name;
    int elem_type = 0;                // ONNX TensorProto.DataType: 1 float, 6 int32, 7 int64, 11 double
    std::vector<std::int64_t> shape;  // -1 for a symbolic or unknown dimension
};

struct OnnxAttribute {
    std::string name;
    std::optional<double> number;      // an f or i attribute
    std::vector<std::int64_t> ints;    // an ints attribute
    std::string tensor;                // a t attribute: the TensorProto's bytes
};

struct OnnxNode {
    std::string name, op;
    std::vector<std::string> inputs, outputs;  // tensor names; "" for an optional input left out
    std::vector<OnnxAttribute> attributes;
    const OnnxAttribute* attribute(std::string_view key) const;
};

struct OnnxModelInfo {
    std::vector<OnnxTensorInfo> inputs;  // graph inputs that are not initializers
    std::vector<OnnxTensorInfo> outputs;
    std::vector<OnnxNode> nodes;         // in the file's order
    std::map<std::string, std::string> initializers;  // name -> the TensorProto's bytes (checked)
};

// Throws rrcf::Error(path, ...) when the bytes are not an ONNX model.
OnnxModelInfo read_onnx_info(const std::string& bytes, const std::string& path);

// A numeric tensor's values, whatever its element type (float, double, the
// integers), in row-major order. nullopt for another type (strings, float16).
struct OnnxConstant {
    std::vector<std::int64_t> dims;
    std::vector<double> values;
};
std::optional<OnnxConstant> read_onnx_constant(std::string_view tensor);

const char* onnx_type_name(int elem_type);
std::string shape_text(const std::vector<std::int64_t>& shape);

}  // namespace rrcf
