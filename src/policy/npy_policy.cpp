// NumPy .npy tables (format versions 1-3), memory-mapped: one integer action per
// state index, C order, shape (|S|,) or the factor sizes.
#include <cstring>
#include <regex>

#include "rrcf/error.hpp"
#include "rrcf/policy_file.hpp"
#include "util/files.hpp"

namespace rrcf {

namespace {

const char* const kNpyHint = "save with numpy.save(path, actions.astype(numpy.int64)), C order";

struct NpyHeader {
    char kind = 'i';  // 'i' signed, 'u' unsigned
    int itemsize = 8;
    bool big_endian = false;
    std::vector<std::uint64_t> shape;
    std::size_t data_offset = 0;
};

NpyHeader parse_header(const files::MappedFile& file, const std::string& path) {
    const unsigned char* d = file.data();
    const std::size_t n = file.size();
    if (n < 10 || std::memcmp(d, "\x93NUMPY", 6) != 0) throw Error(path, "not a NumPy .npy file (bad magic)", kNpyHint);
    const int major = d[6];
    std::size_t header_len = 0, start = 0;
    if (major == 1) {
        header_len = d[8] | (d[9] << 8);
        start = 10;
    } else if (major == 2 || major == 3) {
        if (n < 12) throw Error(path, "truncated .npy header", kNpyHint);
        header_len = d[8] | (d[9] << 8) | (d[10] << 16) | (static_cast<std::size_t>(d[11]) << 24);
        start = 12;
    } else {
        throw Error(path, "unsupported .npy format version " + std::to_string(major), kNpyHint);
    }
    if (start + header_len > n) throw Error(path, "truncated .npy header", kNpyHint);
    const std::string header(reinterpret_cast<const char*>(d + start), header_len);

    NpyHeader h;
    h.data_offset = start + header_len;
    std::smatch m;
    if (!std::regex_search(header, m, std::regex(R"('descr'\s*:\s*'([<>|=])([a-zA-Z])(\d+)')")))
        throw Error(path, "the .npy header has no readable 'descr'", kNpyHint);
    h.big_endian = m[1] == ">";
    h.kind = m[2].str()[0];
    h.itemsize = std::stoi(m[3]);
    if ((h.kind != 'i' && h.kind != 'u') || (h.itemsize != 1 && h.itemsize != 2 && h.itemsize != 4 && h.itemsize != 8))
        throw Error(path, "dtype '" + m[1].str() + m[2].str() + m[3].str() + "' is not an integer type",
                    "actions must be stored as int8..int64 or uint8..uint64");
    if (!std::regex_search(header, m, std::regex(R"('fortran_order'\s*:\s*(True|False))")))
        throw Error(path, "the .npy header has no readable 'fortran_order'", kNpyHint);
    if (m[1] == "True")
        throw Error(path, "the array is in Fortran order", "save it in C order (numpy.ascontiguousarray)");
    if (!std::regex_search(header, m, std::regex(R"('shape'\s*:\s*\(([^)]*)\))")))
        throw Error(path, "the .npy header has no readable 'shape'", kNpyHint);
    const std::string dims = m[1];
    const std::regex number(R"(\d+)");
    for (auto it = std::sregex_iterator(dims.begin(), dims.end(), number); it != std::sregex_iterator(); ++it)
        h.shape.push_back(std::stoull(it->str()));
    return h;
}

class NpyPolicy final : public Policy {
public:
    NpyPolicy(const Spec& spec, const std::string& path)
        : space_(spec.space), path_(path), file_(path, "check the path given to --policy"),
          actions_(static_cast<std::int64_t>(spec.actions.size())) {
        h_ = parse_header(file_, path);
        std::string expected = "(" + std::to_string(space_.size) + ",) or (";
        for (std::size_t j = 0; j < space_.factors.size(); ++j)
            expected += (j ? ", " : "") + std::to_string(space_.factors[j].size);
        expected += ")";
        bool shape_ok = h_.shape.size() == 1 && h_.shape[0] == space_.size;
        if (!shape_ok && h_.shape.size() == space_.factors.size()) {
            shape_ok = true;
            for (std::size_t j = 0; j < h_.shape.size(); ++j)
                shape_ok = shape_ok && h_.shape[j] == space_.factors[j].size;
        }
        if (!shape_ok) {
            std::string got = "(";
            for (std::size_t j = 0; j < h_.shape.size(); ++j) got += (j ? ", " : "") + std::to_string(h_.shape[j]);
            throw Error(path, "array shape " + got + (h_.shape.size() == 1 ? ",)" : ")") + " does not match the spec",
                        "expected " + expected);
        }
        const std::size_t need = h_.data_offset + space_.size * static_cast<std::size_t>(h_.itemsize);
        if (file_.size() < need)
            throw Error(path,
                        "truncated data: " + std::to_string(file_.size() - h_.data_offset) + " bytes, expected " +
                            std::to_string(need - h_.data_offset),
                        kNpyHint);
        data_ = file_.data() + h_.data_offset;
    }

    void act(std::span<const StateIndex> states, std::span<ActionId> out) override {
        switch (h_.itemsize * (h_.kind == 'u' ? -1 : 1)) {
            case 1: return read<std::int8_t>(states, out);
            case 2: return read<std::int16_t>(states, out);
            case 4: return read<std::int32_t>(states, out);
            case 8: return read<std::int64_t>(states, out);
            case -1: return read<std::uint8_t>(states, out);
            case -2: return read<std::uint16_t>(states, out);
            case -4: return read<std::uint32_t>(states, out);
            default: return read<std::uint64_t>(states, out);
        }
    }

private:
    template <class T>
    void read(std::span<const StateIndex> states, std::span<ActionId> out) const {
        for (std::size_t i = 0; i < states.size(); ++i) {
            T v;
            std::memcpy(&v, data_ + states[i] * sizeof(T), sizeof(T));
            if (h_.big_endian && sizeof(T) > 1) {
                unsigned char b[sizeof(T)];
                std::memcpy(b, &v, sizeof(T));
                for (std::size_t x = 0; x < sizeof(T) / 2; ++x) std::swap(b[x], b[sizeof(T) - 1 - x]);
                std::memcpy(&v, b, sizeof(T));
            }
            const auto a = static_cast<std::int64_t>(v);
            if (a < 0 || a >= actions_ ||
                (std::is_same_v<T, std::uint64_t> && static_cast<std::uint64_t>(v) > 1u << 30))
                throw Error(path_,
                            "state " + state_text(space_, states[i]) + " has action " + std::to_string(v) +
                                ", outside the " + std::to_string(actions_) + " declared actions",
                            "actions are indices 0.." + std::to_string(actions_ - 1));
            out[i] = static_cast<ActionId>(a);
        }
    }

    const Space& space_;
    std::string path_;
    files::MappedFile file_;
    std::int64_t actions_;
    NpyHeader h_;
    const unsigned char* data_ = nullptr;
};

}  // namespace

std::unique_ptr<Policy> load_npy_policy(const Spec& spec, const std::string& path, const PolicyOptions&) {
    return std::make_unique<NpyPolicy>(spec, path);
}

}  // namespace rrcf
