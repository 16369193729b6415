#pragma once
// How the atlas' distance transform splits a space it cannot hold at once
// (AtlasOptions::slab_bytes; private to src/core/, and its tests).
#include <cstdint>

#include "rrcf/space.hpp"

namespace rrcf {

// The passes of factors `inner`.. run within each of `slabs` slabs of `slab`
// consecutive states (one value of the factors before `inner`), then those of
// the factors before it on blocks of `width` columns (the same offset in every
// slab). One slab (inner 0) where the whole space fits `budget`, the budget is
// 0, or no split keeps a block of every slab within it whose rows take at
// least budget / kReadsPerBudget bytes (512 of a 32 MiB budget: a narrower
// block is read back a few bytes a call).
inline constexpr std::uint64_t kReadsPerBudget = 1 << 16;

struct SlabPlan {
    std::size_t inner = 0;
    StateIndex slab = 0, slabs = 1, width = 0;
};

// For cells of `cell` bytes, at most `budget` bytes of them at once: the
// largest slab that fits, and the widest block of columns that fits.
SlabPlan plan_slabs(const Space& space, std::uint64_t cell, std::uint64_t budget);

}  // namespace rrcf
