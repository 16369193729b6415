// --region-output mask's arrays: the region as a NumPy uint8 mask over the
// state index, the minimal counterfactuals as their state indices.
#include <algorithm>
#include <filesystem>

#include "rrcf/output.hpp"
#include "rrcf/report.hpp"

namespace rrcf {

namespace {

// A version 1.0 NPY header for a 1-D array, padded to 64 bytes.
std::string npy_header(const char* descr, std::uint64_t length) {
    std::string header =
        std::string("{'descr': '") + descr + "', 'fortran_order': False, 'shape': (" + std::to_string(length) + ",), }";
    while ((10 + header.size() + 1) % 64) header += ' ';
    header += '\n';
    std::string head = "\x93NUMPY";
    head += '\x01';
    head += '\x00';
    head += static_cast<char>(header.size() & 0xff);
    head += static_cast<char>(header.size() >> 8);
    return head + header;
}

}  // namespace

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
        const std::string head = npy_header("<u8", indices.size());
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
        const std::string head = npy_header("|u1", space.size);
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
