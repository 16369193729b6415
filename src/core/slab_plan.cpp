#include "core/slab_plan.hpp"

#include <algorithm>

namespace rrcf {

SlabPlan plan_slabs(const Space& space, std::uint64_t cell, std::uint64_t budget) {
    const SlabPlan whole{0, space.size, 1, space.size};
    if (budget == 0 || space.size * cell <= budget) return whole;
    for (std::size_t m = 1; m <= space.factors.size(); ++m) {
        const StateIndex slab = space.strides[m - 1];
        if (slab * cell > budget) continue;
        const StateIndex slabs = space.size / slab, width = std::min(slab, budget / (slabs * cell));
        // Blocks narrower than this would be read back in reads of a few bytes.
        const StateIndex narrowest =
            std::min(slab, std::max<StateIndex>(1, (budget / kReadsPerBudget + cell - 1) / cell));
        if (width < narrowest) return whole;  // a smaller slab only narrows them more
        return {m, slab, slabs, width};
    }
    return whole;
}

}  // namespace rrcf
