#include "policy/onnx/onnx_model.hpp"

#include <set>
#include <string_view>

#include "rrcf/error.hpp"

namespace rrcf {

namespace {

struct NotOnnx {};

// A protobuf message: a sequence of (field number, wire type, value) records.
class Message {
public:
    explicit Message(std::string_view bytes) : rest_(bytes) {}

    // Advances to the next field; false at the end.
    bool next() {
        if (rest_.empty()) return false;
        const std::uint64_t key = varint();
        field_ = static_cast<int>(key >> 3);
        wire_ = static_cast<int>(key & 7);
        switch (wire_) {
            case 0: value_ = varint(); break;
            case 1: skip(8); break;
            case 2: {
                const std::uint64_t n = varint();
                if (n > rest_.size()) throw NotOnnx{};
                bytes_ = rest_.substr(0, n);
                rest_.remove_prefix(n);
                break;
            }
            case 5: skip(4); break;
            default: throw NotOnnx{};
        }
        if (field_ == 0) throw NotOnnx{};
        return true;
    }
    int field() const { return field_; }
    bool is_bytes() const { return wire_ == 2; }
    bool is_varint() const { return wire_ == 0; }
    std::string_view bytes() const { return bytes_; }
    std::uint64_t value() const { return value_; }

private:
    std::uint64_t varint() {
        std::uint64_t v = 0;
        for (int shift = 0; shift < 64; shift += 7) {
            if (rest_.empty()) throw NotOnnx{};
            const auto b = static_cast<unsigned char>(rest_.front());
            rest_.remove_prefix(1);
            v |= static_cast<std::uint64_t>(b & 0x7f) << shift;
            if (!(b & 0x80)) return v;
        }
        throw NotOnnx{};
    }
    void skip(std::size_t n) {
        if (n > rest_.size()) throw NotOnnx{};
        rest_.remove_prefix(n);
    }
    std::string_view rest_, bytes_;
    std::uint64_t value_ = 0;
    int field_ = 0, wire_ = 0;
};

OnnxTensorInfo value_info(std::string_view bytes) {
    OnnxTensorInfo t;
    for (Message m(bytes); m.next();) {
        if (m.field() == 1 && m.is_bytes()) t.name = m.bytes();
        if (m.field() != 2 || !m.is_bytes()) continue;  // TypeProto
        for (Message type(m.bytes()); type.next();) {
            if (type.field() != 1 || !type.is_bytes()) continue;  // tensor_type
            for (Message tensor(type.bytes()); tensor.next();) {
                if (tensor.field() == 1 && tensor.is_varint()) t.elem_type = static_cast<int>(tensor.value());
                if (tensor.field() != 2 || !tensor.is_bytes()) continue;  // shape
                for (Message shape(tensor.bytes()); shape.next();) {
                    if (shape.field() != 1 || !shape.is_bytes()) continue;  // dim
                    std::int64_t d = -1;
                    for (Message dim(shape.bytes()); dim.next();)
                        if (dim.field() == 1 && dim.is_varint()) d = static_cast<std::int64_t>(dim.value());
                    t.shape.push_back(d);
                }
            }
        }
    }
    return t;
}

}  // namespace

OnnxModelInfo read_onnx_info(const std::string& bytes, const std::string& path) {
    const char* const hint = "export the policy with torch.onnx.export or an ONNX converter";
    if (bytes.empty()) throw Error(path, "the ONNX file is empty", hint);
    OnnxModelInfo info;
    try {
        bool have_ir = false, have_graph = false;
        std::set<std::string> initializers;
        std::vector<OnnxTensorInfo> inputs;
        for (Message model(bytes); model.next();) {
            if (model.field() == 1 && model.is_varint()) have_ir = true;
            if (model.field() != 7 || !model.is_bytes()) continue;  // graph
            have_graph = true;
            for (Message graph(model.bytes()); graph.next();) {
                if (!graph.is_bytes()) continue;
                if (graph.field() == 1) {  // node
                    std::string name, op;
                    for (Message node(graph.bytes()); node.next();) {
                        if (node.field() == 3 && node.is_bytes()) name = node.bytes();
                        if (node.field() == 4 && node.is_bytes()) op = node.bytes();
                    }
                    info.nodes.emplace_back(name, op);
                } else if (graph.field() == 5) {  // initializer: TensorProto, name = 8
                    for (Message tensor(graph.bytes()); tensor.next();)
                        if (tensor.field() == 8 && tensor.is_bytes()) initializers.insert(std::string(tensor.bytes()));
                } else if (graph.field() == 11) {
                    inputs.push_back(value_info(graph.bytes()));
                } else if (graph.field() == 12) {
                    info.outputs.push_back(value_info(graph.bytes()));
                }
            }
        }
        if (!have_ir || !have_graph) throw NotOnnx{};
        for (OnnxTensorInfo& t : inputs)
            if (!initializers.count(t.name)) info.inputs.push_back(std::move(t));
    } catch (const NotOnnx&) {
        throw Error(path, "not an ONNX model (the file is truncated or of another kind)", hint);
    }
    if (info.inputs.empty() || info.outputs.empty() || info.nodes.empty())
        throw Error(path, "the ONNX graph has no inputs, outputs or nodes", hint);
    return info;
}

const char* onnx_type_name(int t) {
    switch (t) {
        case 1: return "float32";
        case 2: return "uint8";
        case 3: return "int8";
        case 6: return "int32";
        case 7: return "int64";
        case 9: return "bool";
        case 10: return "float16";
        case 11: return "float64";
        default: return "other";
    }
}

std::string shape_text(const std::vector<std::int64_t>& shape) {
    std::string s = "[";
    for (std::size_t i = 0; i < shape.size(); ++i)
        s += (i ? "," : "") + (shape[i] < 0 ? std::string("N") : std::to_string(shape[i]));
    return s + "]";
}

}  // namespace rrcf
