// NumPy .npy tables (format versions 1-3), memory-mapped: one integer action per
// state index, C order, shape (|S|,) or the factor sizes.
#include <cctype>
#include <algorithm>
#include <cstring>
#include <string_view>

#include "policy/word_mask.hpp"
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

// numpy itself refuses headers over 10000 bytes by default; this leaves room.
constexpr std::size_t kMaxHeaderBytes = 1 << 20;

// The header's Python dict literal, read by hand: a regex over it would recurse
// once per byte (a long header overflows the stack) and hide overflow.
class HeaderReader {
public:
    HeaderReader(std::string_view text, const std::string& path) : text_(text), path_(path) {}

    NpyHeader read() {
        NpyHeader h;
        bool descr = false, order = false, shape = false;
        expect('{');
        while (!take('}')) {
            const std::string key = quoted();
            expect(':');
            if (key == "descr") {
                dtype(quoted(), h);
                descr = true;
            } else if (key == "fortran_order") {
                if (word() == "True")
                    throw Error(path_, "the array is in Fortran order", "save it in C order (numpy.ascontiguousarray)");
                order = true;
            } else if (key == "shape") {
                h.shape = dims();
                shape = true;
            } else {
                fail("unknown key '" + key + "'");
            }
            if (!take(',')) {
                expect('}');
                break;
            }
        }
        if (!descr || !order || !shape)
            fail(std::string("no '") + (!descr ? "descr" : !order ? "fortran_order" : "shape") + "'");
        return h;
    }

private:
    [[noreturn]] void fail(const std::string& what) const {
        throw Error(path_, "the .npy header is not readable: " + what, kNpyHint);
    }
    void skip_space() {
        while (at_ < text_.size() && (text_[at_] == ' ' || text_[at_] == '\n' || text_[at_] == '\t')) ++at_;
    }
    bool take(char c) {
        skip_space();
        if (at_ < text_.size() && text_[at_] == c) return ++at_, true;
        return false;
    }
    void expect(char c) {
        if (!take(c)) fail(std::string("expected '") + c + "'");
    }
    std::string quoted() {
        skip_space();
        if (at_ >= text_.size() || (text_[at_] != '\'' && text_[at_] != '"')) fail("expected a quoted name");
        const char quote = text_[at_++];
        const std::size_t end = text_.find(quote, at_);
        if (end == std::string_view::npos || end - at_ > 64) fail("an unterminated or overlong name");
        const std::string s(text_.substr(at_, end - at_));
        at_ = end + 1;
        return s;
    }
    std::string word() {
        skip_space();
        const std::size_t from = at_;
        while (at_ < text_.size() && std::isalpha(static_cast<unsigned char>(text_[at_]))) ++at_;
        const std::string w(text_.substr(from, at_ - from));
        if (w != "True" && w != "False") fail("fortran_order is neither True nor False");
        return w;
    }
    std::vector<std::uint64_t> dims() {
        expect('(');
        std::vector<std::uint64_t> shape;
        while (!take(')')) {
            skip_space();
            std::uint64_t d = 0;
            const std::size_t from = at_;
            for (; at_ < text_.size() && std::isdigit(static_cast<unsigned char>(text_[at_])); ++at_)
                if (__builtin_mul_overflow(d, 10, &d) || __builtin_add_overflow(d, text_[at_] - '0', &d) ||
                    d > (std::uint64_t{1} << 63))
                    throw Error(path_, "a dimension of the array shape is larger than 2^63",
                                "this cannot be a table of the spec's states");
            if (at_ == from) fail("a dimension is not a number");
            if (shape.size() == 64) fail("more than 64 dimensions");
            shape.push_back(d);
            if (!take(',')) {
                expect(')');
                break;
            }
        }
        return shape;
    }
    void dtype(const std::string& d, NpyHeader& h) const {
        const bool sized = d.size() == 3 && (d[0] == '<' || d[0] == '>' || d[0] == '|' || d[0] == '=') &&
                           (d[1] == 'i' || d[1] == 'u') && (d[2] == '1' || d[2] == '2' || d[2] == '4' || d[2] == '8');
        if (!sized)
            throw Error(path_, "dtype '" + d + "' is not an integer type",
                        "actions must be stored as int8..int64 or uint8..uint64");
        h.big_endian = d[0] == '>';
        h.kind = d[1];
        h.itemsize = d[2] - '0';
    }

    std::string_view text_;
    const std::string& path_;
    std::size_t at_ = 0;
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
    if (header_len > kMaxHeaderBytes)
        throw Error(path, "the .npy header is " + std::to_string(header_len) + " bytes long, over 1 MiB", kNpyHint);
    if (start + header_len > n) throw Error(path, "truncated .npy header", kNpyHint);
    NpyHeader h = HeaderReader(std::string_view(reinterpret_cast<const char*>(d + start), header_len), path).read();
    h.data_offset = start + header_len;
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
        // The shape matched the spec, so the entry count is the space's size;
        // its bytes may still pass 2^64, and are checked without wrapping.
        std::uint64_t bytes = 0;
        const std::uint64_t have = file_.size() - h_.data_offset;
        if (__builtin_mul_overflow(space_.size, static_cast<std::uint64_t>(h_.itemsize), &bytes) || have < bytes)
            throw Error(path,
                        "truncated data: " + std::to_string(have) + " bytes, expected " + std::to_string(space_.size) +
                            " entries of " + std::to_string(h_.itemsize) + " bytes",
                        kNpyHint);
        data_ = file_.data() + h_.data_offset;
    }

    bool answers_from_memory() const override { return true; }
    // One-byte tables: the entries compared 64 at a time (wider ones are asked per state).
    bool action_word(std::uint64_t word, ActionId action, std::uint64_t& mask) override {
        if (h_.itemsize != 1 || word >= (space_.size + 63) / 64) return false;
        const std::size_t n = static_cast<std::size_t>(std::min<StateIndex>(64, space_.size - word * 64));
        const unsigned char* at = data_ + word * 64;
        mask = h_.kind == 'u' ? equal_mask(at, n, action) : equal_mask(reinterpret_cast<const std::int8_t*>(at), n, action);
        return true;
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
