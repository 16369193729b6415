#include "policy/onnx/onnx_model.hpp"

#include <bit>
#include <optional>
#include <set>
#include <string_view>

#include "rrcf/error.hpp"

namespace rrcf {

namespace {

struct NotOnnx {};

// Reads one base-128 varint off the front of `rest`.
std::uint64_t take_varint(std::string_view& rest) {
    std::uint64_t v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
        if (rest.empty()) throw NotOnnx{};
        const auto b = static_cast<unsigned char>(rest.front());
        rest.remove_prefix(1);
        v |= static_cast<std::uint64_t>(b & 0x7f) << shift;
        if (!(b & 0x80)) return v;
    }
    throw NotOnnx{};
}

// A fixed-width field's bytes as the little-endian integer they are.
std::uint64_t little_endian(std::string_view b) {
    std::uint64_t v = 0;
    for (std::size_t i = b.size(); i-- > 0;) v = v << 8 | static_cast<unsigned char>(b[i]);
    return v;
}
float float_of(std::string_view b) { return std::bit_cast<float>(static_cast<std::uint32_t>(little_endian(b))); }
double double_of(std::string_view b) { return std::bit_cast<double>(little_endian(b)); }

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
            case 1: fixed(8); break;
            case 2: {
                const std::uint64_t n = varint();
                if (n > rest_.size()) throw NotOnnx{};
                bytes_ = rest_.substr(0, n);
                rest_.remove_prefix(n);
                break;
            }
            case 5: fixed(4); break;
            default: throw NotOnnx{};
        }
        if (field_ == 0) throw NotOnnx{};
        return true;
    }
    int field() const { return field_; }
    int wire() const { return wire_; }
    bool is_bytes() const { return wire_ == 2; }
    bool is_varint() const { return wire_ == 0; }
    std::string_view bytes() const { return bytes_; }  // a length-delimited or fixed-width field's bytes
    std::uint64_t value() const { return value_; }

private:
    std::uint64_t varint() { return take_varint(rest_); }
    void fixed(std::size_t n) {
        if (n > rest_.size()) throw NotOnnx{};
        bytes_ = rest_.substr(0, n);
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

// TensorProto.DataType -> bytes per element (0: not a fixed-size number).
std::size_t element_bytes(std::uint64_t type) {
    switch (type) {
        case 2:
        case 3:
        case 9: return 1;  // uint8, int8, bool
        case 4:
        case 5:
        case 10:
        case 16: return 2;  // uint16, int16, float16, bfloat16
        case 1:
        case 6:
        case 12: return 4;  // float, int32, uint32
        case 7:
        case 11:
        case 13: return 8;  // int64, double, uint64
        default: return 0;
    }
}

// How many values one (packed or not) repeated numeric field record holds.
std::uint64_t values_in(const Message& m, std::size_t fixed_width) {
    if (!m.is_bytes()) return 1;
    const std::string_view b = m.bytes();
    if (fixed_width) {
        if (b.size() % fixed_width) throw NotOnnx{};
        return b.size() / fixed_width;
    }
    std::uint64_t n = 0;
    for (const char c : b) n += !(static_cast<unsigned char>(c) & 0x80);
    if (!b.empty() && (static_cast<unsigned char>(b.back()) & 0x80)) throw NotOnnx{};
    return n;
}

// A TensorProto (an initializer or a constant) must hold exactly the values its
// dims claim: OpenCV's importer trusts the dims and reads past the end.
// Returns the tensor's name.
std::string check_tensor(std::string_view bytes, const std::string& path, const std::string& owner = "") {
    std::string name;
    std::vector<std::uint64_t> dims;
    std::uint64_t type = 0, typed = 0;
    std::optional<std::uint64_t> raw;
    bool external = false;
    for (Message t(bytes); t.next();) {
        switch (t.field()) {
            case 1:  // dims, packed or not
                if (t.is_bytes()) {
                    for (std::string_view rest = t.bytes(); !rest.empty();) dims.push_back(take_varint(rest));
                } else if (t.is_varint()) {
                    dims.push_back(t.value());
                }
                break;
            case 2:
                if (t.is_varint()) type = t.value();
                break;
            case 4: typed += values_in(t, 4); break;  // float_data
            case 5:
            case 7:
            case 11: typed += values_in(t, 0); break;  // int32, int64, uint64 data
            case 10: typed += values_in(t, 8); break;  // double_data
            case 6: ++typed; break;                    // string_data
            case 8:
                if (t.is_bytes()) name = t.bytes();
                break;
            case 9:
                if (t.is_bytes()) raw = t.bytes().size();
                break;
            case 13: external = true; break;
            case 14: external = external || (t.is_varint() && t.value() == 1); break;
            default: break;
        }
    }
    const std::string what =
        name.empty() && !owner.empty() ? "the tensor of node '" + owner + "'" : "tensor '" + name + "'";
    const char* const hint = "the file is damaged or was not written by an ONNX exporter; export the network again";
    if (external)
        throw Error(path, what + " keeps its values in an external file, which rrcf does not read",
                    "export the network as one file (torch.onnx.export without external data)");
    if (type == 0 || type > 16) throw Error(path, what + " has no known element type", hint);
    std::uint64_t count = 1;
    for (std::uint64_t d : dims)
        if (d > (std::uint64_t{1} << 40) || __builtin_mul_overflow(count, d, &count) ||
            count > (std::uint64_t{1} << 40))
            throw Error(path, what + " has impossible dimensions", hint);
    const std::size_t width = element_bytes(type);
    if (width == 0) return name;  // strings and complex numbers: not what a policy network holds; OpenCV refuses them
    const std::uint64_t held = raw ? *raw / width : typed;
    if ((raw && *raw % width) || held != count)
        throw Error(path,
                    what + " claims " + std::to_string(count) + " values of " + onnx_type_name(static_cast<int>(type)) +
                        " but holds " + std::to_string(held),
                    hint);
    return name;
}

// The tensors a node carries in its attributes (Constant's value, for one).
void check_node_tensors(std::string_view node, const std::string& node_name, const std::string& path) {
    for (Message n(node); n.next();) {
        if (n.field() != 5 || !n.is_bytes()) continue;  // attribute
        for (Message a(n.bytes()); a.next();)
            if ((a.field() == 5 || a.field() == 10) && a.is_bytes()) check_tensor(a.bytes(), path, node_name);
    }
}

// AttributeProto: name 1, f 2 (fixed32), i 3, t 5, ints 8 (packed or not).
OnnxAttribute attribute_of(std::string_view bytes) {
    OnnxAttribute a;
    for (Message m(bytes); m.next();) {
        if (m.field() == 1 && m.is_bytes()) a.name = m.bytes();
        if (m.field() == 2 && m.wire() == 5) a.number = static_cast<double>(float_of(m.bytes()));
        if (m.field() == 3 && m.is_varint()) a.number = static_cast<double>(static_cast<std::int64_t>(m.value()));
        if (m.field() == 5 && m.is_bytes()) a.tensor = m.bytes();
        if (m.field() == 8 && m.is_varint()) a.ints.push_back(static_cast<std::int64_t>(m.value()));
        if (m.field() == 8 && m.is_bytes())
            for (std::string_view rest = m.bytes(); !rest.empty();)
                a.ints.push_back(static_cast<std::int64_t>(take_varint(rest)));
    }
    return a;
}

// NodeProto: input 1, output 2, name 3, op_type 4, attribute 5.
OnnxNode node_of(std::string_view bytes) {
    OnnxNode n;
    for (Message m(bytes); m.next();) {
        if (!m.is_bytes()) continue;
        switch (m.field()) {
            case 1: n.inputs.emplace_back(m.bytes()); break;
            case 2: n.outputs.emplace_back(m.bytes()); break;
            case 3: n.name = m.bytes(); break;
            case 4: n.op = m.bytes(); break;
            case 5: n.attributes.push_back(attribute_of(m.bytes())); break;
            default: break;
        }
    }
    return n;
}

// Appends a repeated numeric field's values (packed or one per record).
void append_values(const Message& m, std::uint64_t type, std::vector<double>& out) {
    if (m.is_varint()) {
        out.push_back(static_cast<double>(static_cast<std::int64_t>(m.value())));
        return;
    }
    if (m.wire() == 5 || m.wire() == 1) {
        out.push_back(m.wire() == 5 ? float_of(m.bytes()) : double_of(m.bytes()));
        return;
    }
    std::string_view rest = m.bytes();
    if (type == 1)
        for (; rest.size() >= 4; rest.remove_prefix(4)) out.push_back(float_of(rest.substr(0, 4)));
    else if (type == 11)
        for (; rest.size() >= 8; rest.remove_prefix(8)) out.push_back(double_of(rest.substr(0, 8)));
    else
        while (!rest.empty()) out.push_back(static_cast<double>(static_cast<std::int64_t>(take_varint(rest))));
}

// raw_data: little-endian values of the element type.
std::optional<std::vector<double>> raw_values(std::string_view raw, std::uint64_t type) {
    std::vector<double> out;
    const std::size_t width = element_bytes(type);
    if (!width || raw.size() % width) return std::nullopt;
    for (; !raw.empty(); raw.remove_prefix(width)) {
        const std::string_view v = raw.substr(0, width);
        switch (type) {
            case 1: out.push_back(float_of(v)); break;
            case 11: out.push_back(double_of(v)); break;
            case 6: out.push_back(static_cast<std::int32_t>(little_endian(v))); break;
            case 7: out.push_back(static_cast<double>(static_cast<std::int64_t>(little_endian(v)))); break;
            default: return std::nullopt;
        }
    }
    return out;
}

}  // namespace

const OnnxAttribute* OnnxNode::attribute(std::string_view key) const {
    for (const OnnxAttribute& a : attributes)
        if (a.name == key) return &a;
    return nullptr;
}

std::optional<OnnxConstant> read_onnx_constant(std::string_view tensor) {
    try {
        OnnxConstant c;
        std::uint64_t type = 0;
        std::optional<std::string_view> raw;
        std::vector<double> typed;
        for (Message t(tensor); t.next();)  // the type first: a writer may put it after the values
            if (t.field() == 2 && t.is_varint()) type = t.value();
        for (Message t(tensor); t.next();) {
            if (t.field() == 1 && t.is_varint()) c.dims.push_back(static_cast<std::int64_t>(t.value()));
            if (t.field() == 1 && t.is_bytes())
                for (std::string_view rest = t.bytes(); !rest.empty();)
                    c.dims.push_back(static_cast<std::int64_t>(take_varint(rest)));
            if (t.field() == 9 && t.is_bytes()) raw = t.bytes();
            if (t.field() == 4 || t.field() == 5 || t.field() == 7 || t.field() == 10) append_values(t, type, typed);
        }
        if (type != 1 && type != 6 && type != 7 && type != 11) return std::nullopt;
        if (raw) {
            auto values = raw_values(*raw, type);
            if (!values) return std::nullopt;
            c.values = std::move(*values);
        } else {
            c.values = std::move(typed);
        }
        std::uint64_t count = 1;
        for (std::int64_t d : c.dims)
            if (d < 0 || __builtin_mul_overflow(count, static_cast<std::uint64_t>(d), &count)) return std::nullopt;
        if (count != c.values.size()) return std::nullopt;
        return c;
    } catch (const NotOnnx&) {
        return std::nullopt;
    }
}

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
                    info.nodes.push_back(node_of(graph.bytes()));
                    check_node_tensors(graph.bytes(), info.nodes.back().name, path);
                } else if (graph.field() == 5) {  // initializer: TensorProto, name = 8
                    const std::string name = check_tensor(graph.bytes(), path);
                    initializers.insert(name);
                    info.initializers[name] = graph.bytes();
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
