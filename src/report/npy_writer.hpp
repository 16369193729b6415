#pragma once
// NumPy (format 1.0) 1-D arrays written element by element (private to src/report/).
#include <cstdint>
#include <string>

#include "rrcf/output.hpp"

namespace rrcf::npy {

// The header of a 1-D array of `length` elements of `descr` ('|u1', '<i2', ...), padded to 64 bytes.
std::string header(const char* descr, std::uint64_t length);

// The smallest signed little-endian integer type holding every value in
// [lo, hi]: "|i1", "<i2", "<i4" or "<i8", and its size in bytes.
struct IntType {
    const char* descr;
    int bytes;
};
IntType smallest_signed(std::int64_t lo, std::int64_t hi);

// Writes `length` values value(i), as `type`, through `sink` (buffered).
template <class Value>
void write_ints(const ByteSink& sink, IntType type, std::uint64_t length, Value&& value) {
    const std::string head = header(type.descr, length);
    sink(head.data(), head.size());
    std::string buffer;
    buffer.reserve(1 << 20);
    for (std::uint64_t i = 0; i < length; ++i) {
        const auto v = static_cast<std::uint64_t>(static_cast<std::int64_t>(value(i)));
        for (int b = 0; b < type.bytes; ++b) buffer.push_back(static_cast<char>((v >> (8 * b)) & 0xff));
        if (buffer.size() + 8 > buffer.capacity()) {
            sink(buffer.data(), buffer.size());
            buffer.clear();
        }
    }
    sink(buffer.data(), buffer.size());
}

}  // namespace rrcf::npy
