// The region as a NumPy uint8 mask over the state index (--region-output mask).
#include "rrcf/output.hpp"
#include "rrcf/report.hpp"

namespace rrcf {

PendingOutput region_mask_output(const std::string& path, const Space& space, const StateSet& region, bool overwrite) {
    std::string header = "{'descr': '|u1', 'fortran_order': False, 'shape': (" + std::to_string(space.size) + ",), }";
    while ((10 + header.size() + 1) % 64) header += ' ';
    header += '\n';
    return PendingOutput(path, overwrite, [&](const ByteSink& sink) {
        std::string head = "\x93NUMPY";
        head += '\x01';
        head += '\x00';
        head += static_cast<char>(header.size() & 0xff);
        head += static_cast<char>(header.size() >> 8);
        sink(head.data(), head.size());
        sink(header.data(), header.size());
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
