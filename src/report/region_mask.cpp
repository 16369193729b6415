// --region-output mask's arrays: the region as a NumPy uint8 mask over the
// state index, the minimal counterfactuals as their state indices.
#include <algorithm>
#include <cstring>
#include <filesystem>

#include "report/npy_writer.hpp"
#include "rrcf/output.hpp"
#include "rrcf/report.hpp"

namespace rrcf {

namespace npy {

std::string header(const char* descr, std::uint64_t length) {
    std::string dict =
        std::string("{'descr': '") + descr + "', 'fortran_order': False, 'shape': (" + std::to_string(length) + ",), }";
    while ((10 + dict.size() + 1) % 64) dict += ' ';
    dict += '\n';
    std::string head = "\x93NUMPY";
    head += '\x01';
    head += '\x00';
    head += static_cast<char>(dict.size() & 0xff);
    head += static_cast<char>(dict.size() >> 8);
    return head + dict;
}

IntType smallest_signed(std::int64_t lo, std::int64_t hi) {
    if (lo >= INT8_MIN && hi <= INT8_MAX) return {"|i1", 1};
    if (lo >= INT16_MIN && hi <= INT16_MAX) return {"<i2", 2};
    if (lo >= INT32_MIN && hi <= INT32_MAX) return {"<i4", 4};
    return {"<i8", 8};
}

}  // namespace npy

std::string minimal_path(const std::string& mask_path) {
    std::filesystem::path p(mask_path);
    p.replace_extension();  // "r.region"
    return p.replace_extension(".minimal.npy").string();
}

PendingOutput state_indices_output(const std::string& path, const std::vector<Counterfactual>& states, bool overwrite) {
    std::vector<std::uint64_t> indices;
    for (const Counterfactual& c : states) indices.push_back(c.state);
    std::sort(indices.begin(), indices.end());
    return PendingOutput(path, overwrite, [&](const ByteSink& sink) {
        const std::string head = npy::header("<u8", indices.size());
        sink(head.data(), head.size());
        for (std::uint64_t v : indices) {  // little-endian, whatever the host
            char bytes[8];
            for (int b = 0; b < 8; ++b) bytes[b] = static_cast<char>((v >> (8 * b)) & 0xff);
            sink(bytes, 8);
        }
    });
}

namespace {

// Bytes [at, at + n) of the mask (0 or 1 each) into out: the dense set's bit
// words spread a byte a bit, branch-free (at and n multiples of 64 but the
// last n); the sparse list's states set in a zeroed chunk from `next` on.
void dense_chunk(const std::vector<std::uint64_t>& words, StateIndex at, std::size_t n, char* out) {
    for (std::size_t i = 0; i < n; i += 64) {
        const std::uint64_t word = words[(at + i) >> 6];
        const std::size_t m = std::min<std::size_t>(64, n - i);
        for (std::size_t b = 0; b < m; ++b) out[i + b] = static_cast<char>((word >> b) & 1);
    }
}

void sparse_chunk(const std::vector<std::uint64_t>& list, std::size_t& next, StateIndex at, std::size_t n,
                  char* out) {
    std::memset(out, 0, n);
    for (; next < list.size() && list[next] < at + n; ++next) out[list[next] - at] = 1;
}

}  // namespace

PendingOutput region_mask_output(const std::string& path, const Space& space, const StateSet& region, bool overwrite) {
    return PendingOutput(path, overwrite, [&](const ByteSink& sink) {
        const std::string head = npy::header("|u1", space.size);
        sink(head.data(), head.size());
        constexpr std::size_t kChunk = std::size_t{1} << 20;  // a multiple of 64
        std::vector<char> buffer(kChunk);
        std::size_t next = 0;  // the sparse list's first state not yet written
        for (StateIndex at = 0; at < space.size; at += kChunk) {
            const std::size_t n = static_cast<std::size_t>(std::min<StateIndex>(kChunk, space.size - at));
            if (region.dense())
                dense_chunk(region.data(), at, n, buffer.data());
            else
                sparse_chunk(region.data(), next, at, n, buffer.data());
            sink(buffer.data(), n);
        }
    });
}

}  // namespace rrcf
