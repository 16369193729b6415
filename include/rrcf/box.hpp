#pragma once
// A box of states: one inclusive range of positions per factor. What a policy
// that bounds its answers (a dense network) can prove an action for at once,
// and how the bounds engine writes a region too large to list.
#include <cstdint>
#include <vector>

#include "rrcf/space.hpp"

namespace rrcf {

struct Box {
    Positions lo, hi;  // per factor, lo[j] <= hi[j] < size
    bool operator==(const Box&) const = default;
};

// Every state of the space.
Box whole_space(const Space& space);
// The box of one state.
Box box_of(const Space& space, StateIndex s);
// Its number of states (fits: a box lies inside the space).
std::uint64_t box_size(const Box& box);
bool contains(const Box& box, const Positions& p);
bool intersects(const Box& a, const Box& b);
Box intersection(const Box& a, const Box& b);  // requires intersects(a, b)

// The smallest distance from state `from` to a state of the box.
Distance box_distance(const Space& space, const Positions& from, const Box& box);

// Calls f(s) for every state of the box, in ascending index order.
template <class F>
void for_each_state(const Space& space, const Box& box, F&& f) {
    Positions p = box.lo;
    const std::size_t k = p.size();
    for (;;) {
        f(state_index(space, p));
        std::size_t j = k;
        while (j-- > 0) {
            if (p[j] < box.hi[j]) {
                ++p[j];
                break;
            }
            p[j] = box.lo[j];
        }
        if (j == static_cast<std::size_t>(-1)) return;
    }
}

}  // namespace rrcf
