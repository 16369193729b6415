#pragma once
// Two explanations equal field by field (timings aside): what the cross-checks
// require of threads, engines and resumed searches.
#include <catch2/catch.hpp>

#include "helpers.hpp"
#include "rrcf/search.hpp"

namespace rrcf::test {

inline void require_same(const Explanation& a, const Explanation& b) {
    REQUIRE(a.seed_action == b.seed_action);
    REQUIRE(a.region.to_vector() == b.region.to_vector());
    REQUIRE(a.boundary_listed == b.boundary_listed);
    REQUIRE(a.boundary.size() == b.boundary.size());
    for (std::size_t i = 0; i < a.boundary.size(); ++i)
        REQUIRE((a.boundary[i].state == b.boundary[i].state && a.boundary[i].distance == b.boundary[i].distance &&
                 a.boundary[i].action == b.boundary[i].action));
    REQUIRE(a.minimal.size() == b.minimal.size());
    for (std::size_t i = 0; i < a.minimal.size(); ++i)
        REQUIRE((a.minimal[i].state == b.minimal[i].state && a.minimal[i].action == b.minimal[i].action &&
                 a.minimal[i].distance == b.minimal[i].distance));
    REQUIRE(a.boundary_size == b.boundary_size);
    REQUIRE(a.rho == b.rho);
    REQUIRE(a.status == b.status);
    REQUIRE(a.metric_minimal == b.metric_minimal);
    REQUIRE(a.nearest_invalid == b.nearest_invalid);
    REQUIRE(a.stopped == b.stopped);
    REQUIRE(a.stats.visited == b.stats.visited);
    REQUIRE(a.stats.opened == b.stats.opened);
    REQUIRE(a.stats.policy_queries == b.stats.policy_queries);
    REQUIRE((a.complete.region == b.complete.region && a.complete.boundary == b.complete.boundary &&
             a.complete.radius == b.complete.radius && a.complete.tied_minima == b.complete.tied_minima));
}

}  // namespace rrcf::test
