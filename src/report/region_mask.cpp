// --region-output mask's arrays: the region as a NumPy uint8 mask over the
// state index, the minimal counterfactuals as their state indices.
#include <algorithm>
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

PendingOutput region_mask_output(const std::string& path, const Space& space, const StateSet& region, bool overwrite) {
    return PendingOutput(path, overwrite, [&](const ByteSink& sink) {
        const std::string head = npy::header("|u1", space.size);
        sink(head.data(), head.size());
        std::vector<char> buffer;
        buffer.reserve(1 << 20);
        auto put = [&](char c) {
            buffer.push_back(c);
            if (buffer.size() == buffer.capacity()) {
                sink(buffer.data(), buffer.size());
                buffer.clear();
            }
        };
        StateIndex next = 0;  // the first index not yet written
        region.for_each([&](StateIndex s) {
            for (; next < s; ++next) put(0);
            put(1);
            ++next;
        });
        for (; next < space.size; ++next) put(0);
        sink(buffer.data(), buffer.size());
    });
}

}  // namespace rrcf
