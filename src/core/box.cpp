#include "rrcf/box.hpp"

#include <algorithm>

namespace rrcf {

Box whole_space(const Space& space) {
    Box b;
    for (const Factor& f : space.factors) {
        b.lo.push_back(0);
        b.hi.push_back(f.size - 1);
    }
    return b;
}

Box box_of(const Space& space, StateIndex s) {
    const Positions p = positions_of(space, s);
    return {p, p};
}

std::uint64_t box_size(const Box& box) {
    std::uint64_t n = 1;
    for (std::size_t j = 0; j < box.lo.size(); ++j) n *= box.hi[j] - box.lo[j] + 1;
    return n;
}

bool contains(const Box& box, const Positions& p) {
    for (std::size_t j = 0; j < p.size(); ++j)
        if (p[j] < box.lo[j] || p[j] > box.hi[j]) return false;
    return true;
}

bool intersects(const Box& a, const Box& b) {
    for (std::size_t j = 0; j < a.lo.size(); ++j)
        if (a.hi[j] < b.lo[j] || b.hi[j] < a.lo[j]) return false;
    return true;
}

Box intersection(const Box& a, const Box& b) {
    Box c = a;
    for (std::size_t j = 0; j < a.lo.size(); ++j) {
        c.lo[j] = std::max(a.lo[j], b.lo[j]);
        c.hi[j] = std::min(a.hi[j], b.hi[j]);
    }
    return c;
}

// Per factor, the nearest position of the range: the term is monotone away
// from `from` for numeric factors; categorical is 0 inside, the weight outside;
// cyclic takes the nearer end either way round.
Distance box_distance(const Space& space, const Positions& from, const Box& box) {
    Distance d = 0;
    for (std::size_t j = 0; j < from.size(); ++j) {
        const std::uint64_t p = from[j], lo = box.lo[j], hi = box.hi[j];
        if (p >= lo && p <= hi) continue;
        d += std::min(factor_distance(space, j, p, lo), factor_distance(space, j, p, hi));
    }
    return d;
}

}  // namespace rrcf
