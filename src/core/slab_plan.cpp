#include "core/slab_plan.hpp"

#include <algorithm>

namespace rrcf {

SlabPlan plan_slabs(const Space& space, std::uint64_t cell, std::uint64_t budget) {
    const SlabPlan whole{0, space.size, 1, space.size};
    if (budget == 0 || space.size * cell <= budget) return whole;
    for (std::size_t m = 1; m <= space.factors.size(); ++m) {
        const StateIndex slab = space.strides[m - 1];
        if (slab * cell > budget) continue;
        const StateIndex slabs = space.size / slab;
        if (slabs * cell > budget) return whole;  // not one column of every slab fits: nothing to gain
        return {m, slab, slabs, std::min(slab, budget / (slabs * cell))};
    }
    return whole;
}

}  // namespace rrcf
