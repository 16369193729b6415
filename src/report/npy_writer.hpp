#pragma once
// NumPy (format 1.0) 1-D arrays of integers, written in chunks (private to src/report/).
#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>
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

// Appends `length` values value(i), as `type`, to `out` (no header).
template <class Value>
void append_ints(std::string& out, IntType type, std::uint64_t length, Value&& value);

// Writes `length` values value(i), as `type`, through `sink` (buffered).
template <class Value>
void write_ints(const ByteSink& sink, IntType type, std::uint64_t length, Value&& value);

namespace detail {

// The values as T. NumPy's '<' types are little-endian, as is every machine
// rrcf builds for.
template <class T, class Value>
void append_as(std::string& out, std::uint64_t length, Value& value) {
    static_assert(std::endian::native == std::endian::little);
    const std::size_t at = out.size();
    out.resize(at + length * sizeof(T));
    for (std::uint64_t k = 0; k < length; ++k) {
        const T v = static_cast<T>(value(k));
        std::memcpy(out.data() + at + k * sizeof(T), &v, sizeof(T));
    }
}

}  // namespace detail

template <class Value>
void append_ints(std::string& out, IntType type, std::uint64_t length, Value&& value) {
    switch (type.bytes) {
        case 1: return detail::append_as<std::int8_t>(out, length, value);
        case 2: return detail::append_as<std::int16_t>(out, length, value);
        case 4: return detail::append_as<std::int32_t>(out, length, value);
        default: return detail::append_as<std::int64_t>(out, length, value);
    }
}

// The header, then the values 64 Ki at a time.
template <class Value>
void write_ints(const ByteSink& sink, IntType type, std::uint64_t length, Value&& value) {
    constexpr std::uint64_t kChunk = 1 << 16;
    std::string bytes = header(type.descr, length);
    for (std::uint64_t i = 0; i < length || !bytes.empty(); i += kChunk) {
        if (i < length)
            append_ints(bytes, type, std::min(kChunk, length - i), [&](std::uint64_t k) { return value(i + k); });
        sink(bytes.data(), bytes.size());
        bytes.clear();
    }
}

}  // namespace rrcf::npy
