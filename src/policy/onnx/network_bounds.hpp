#pragma once
// Bounds on a dense network's outputs over a box of inputs (one interval per
// input), sound for the float32 evaluation rrcf runs, on either runtime and in
// any summation order: interval arithmetic in double, every sum and product
// rounded outward, every layer widened by the worst float32 rounding its
// values can take (a dot product of n terms within gamma(n) of its exact sum,
// Higham's bound; an activation within a few ulps). Where two actions' bounds
// do not overlap, every input of the box takes the same action: the first step
// of certified boxes (issue 33), not yet used by a search.
#include <cstddef>
#include <optional>
#include <vector>

#include "policy/onnx/dense_network.hpp"

namespace rrcf {

struct Interval {
    double lo = 0, hi = 0;
};

// The outputs' bounds for float32 inputs in the box. An interval may be
// infinite (a division by a constant 0, an overflow): it then proves nothing.
std::vector<Interval> output_bounds(const DenseNetwork& net, std::vector<Interval> inputs);

// The argmax (lowest index on ties) of every output the bounds allow, when they
// prove one: its lower bound above every other output's upper bound by more
// than `margin`. nullopt when they do not.
std::optional<std::size_t> certified_argmax(const std::vector<Interval>& outputs, double margin = 0);

}  // namespace rrcf
