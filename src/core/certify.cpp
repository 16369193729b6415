#include "core/certify.hpp"

#include <algorithm>

namespace rrcf {

void certify(Explanation& ex, const SearchEnd& end) {
    ex.region.finish();
    auto by_distance = [](const Counterfactual& a, const Counterfactual& b) {
        return a.distance != b.distance ? a.distance < b.distance : a.state < b.state;
    };
    std::sort(ex.boundary.begin(), ex.boundary.end(), by_distance);
    std::sort(ex.minimal.begin(), ex.minimal.end(), by_distance);
    ex.complete.region = ex.complete.boundary = !end.cut_short;
    ex.nearest_invalid = end.nearest_invalid;
    const Distance nearest_invalid = end.nearest_invalid.value_or(~Distance{0});
    if (end.nearest) {
        const Distance nearest = *end.nearest;
        ex.complete.radius = nearest <= end.settled_below;
        ex.complete.tied_minima = nearest < end.settled_below;
        // Cut short, the bucket order certifies only up to the nearest invalid
        // state: beyond it a detour may reach boundary states late.
        if (end.cut_short && nearest_invalid < nearest) ex.complete.radius = ex.complete.tied_minima = false;
        if (ex.complete.radius) ex.rho = nearest;
        ex.status =
            ex.complete.radius && ex.complete.tied_minima ? CounterfactualStatus::found : CounterfactualStatus::unknown;
        ex.metric_minimal = ex.status == CounterfactualStatus::found && nearest_invalid >= nearest;
    } else if (!end.cut_short) {
        // The region is closed under valid perturbations: without invalid states met, the whole (unfrozen) space.
        ex.status = CounterfactualStatus::proven_absent;
        ex.complete.radius = ex.complete.tied_minima = true;
        ex.metric_minimal = !end.nearest_invalid;
    }
}

}  // namespace rrcf
