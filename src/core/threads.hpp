#pragma once
// How many threads a oneTBB arena gets for `jobs`: at least one, and no more
// than the machine runs at once. oneTBB would ignore the surplus anyway, and
// print a warning on stderr for it.
#include <tbb/info.h>

#include <algorithm>

namespace rrcf {

inline int arena_threads(unsigned jobs) {
    return std::clamp(static_cast<int>(std::min(jobs, 1u << 16)), 1, tbb::info::default_concurrency());
}

}  // namespace rrcf
