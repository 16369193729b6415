#pragma once
// The entries of a dense table equal to one action, 64 at a time, as bits: what
// Policy::action_word answers for tables in memory. One SSE2 byte compare per
// 16 entries for one-byte tables (x86-64 always has SSE2), a loop otherwise.
#include <cstddef>
#include <cstdint>
#include <limits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "rrcf/space.hpp"

namespace rrcf {

// Bit i set when values[i] == action, for i < n <= 64.
template <class T>
std::uint64_t equal_mask(const T* values, std::size_t n, ActionId action) {
    if (action > std::numeric_limits<T>::max()) return 0;  // no entry of this type holds it
    const T a = static_cast<T>(action);
#if defined(__SSE2__)
    if constexpr (sizeof(T) == 1) {
        if (n == 64) {
            const __m128i want = _mm_set1_epi8(static_cast<char>(a));
            std::uint64_t mask = 0;
            for (int k = 0; k < 4; ++k) {
                const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(values + 16 * k));
                const auto bits = static_cast<std::uint32_t>(_mm_movemask_epi8(_mm_cmpeq_epi8(v, want)));
                mask |= static_cast<std::uint64_t>(bits & 0xffff) << (16 * k);
            }
            return mask;
        }
    }
#endif
    std::uint64_t mask = 0;
    for (std::size_t i = 0; i < n; ++i) mask |= static_cast<std::uint64_t>(values[i] == a) << i;
    return mask;
}

}  // namespace rrcf
