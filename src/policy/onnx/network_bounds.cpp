#include "policy/onnx/network_bounds.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace rrcf {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kUnit = 0x1p-24;  // float32's unit roundoff
// glibc's tanhf and expf are within 2 ulps; OpenCV's own kernels are allowed 8
// for tanh and 16 for sigmoid's three roundings and exp (relative), and one
// float32 subnormal step (absolute) each.
constexpr double kTanhUlps = 8, kSigmoidUlps = 16, kTiny = 0x1p-149;

double down(double x) { return std::nextafter(x, -kInf); }
double up(double x) { return std::nextafter(x, kInf); }

// The worst relative error of a float32 sum of n terms: gamma(n) = n u / (1 - n u).
double gamma(std::size_t n) {
    const double nu = static_cast<double>(n) * kUnit;
    return nu < 0.5 ? up(nu / (1 - nu)) : kInf;
}

// Widened by `relative` of its magnitude and `absolute`, both rounded up.
Interval widened(Interval v, double relative, double absolute = 0) {
    const double m = up(std::max(std::abs(v.lo), std::abs(v.hi)) * relative + absolute);
    return {down(v.lo - m), up(v.hi + m)};
}

Interval product(Interval x, double w) {  // x * w, rounded outward
    const double a = x.lo * w, b = x.hi * w;
    return {down(std::min(a, b)), up(std::max(a, b))};
}

// y = alpha * (x W) + beta * c over the box, and the float32 rounding of it.
std::vector<Interval> gemm(const DenseStep& s, const std::vector<Interval>& x) {
    std::vector<Interval> y(s.out);
    for (std::size_t j = 0; j < s.out; ++j) {
        Interval sum{0, 0};
        double magnitude = 0;  // of the terms, for the rounding bound
        for (std::size_t i = 0; i < s.in; ++i) {
            const double w = s.weights[i * s.out + j];
            const Interval t = product(x[i], w);
            sum = {down(sum.lo + t.lo), up(sum.hi + t.hi)};
            magnitude = up(magnitude + std::max(std::abs(t.lo), std::abs(t.hi)));
        }
        const double alpha = s.alpha, beta = s.beta, c = s.constant.empty() ? 0 : s.constant[j];
        Interval v = product(sum, alpha);
        const double bias = beta * c;
        v = {down(v.lo + down(bias)), up(v.hi + up(bias))};
        // float32: the sum's n roundings, alpha's, beta * c's and the final add's
        const double scale = up(up(magnitude * std::abs(alpha)) + std::abs(bias));
        const double error = up(gamma(s.in + 3) * scale);
        y[j] = {down(v.lo - error), up(v.hi + error)};
    }
    return y;
}

Interval monotone(Interval x, double (*f)(double)) { return {f(x.lo), f(x.hi)}; }

Interval elementwise(const DenseStep& s, Interval x, std::size_t column) {
    using Op = DenseStep::Op;
    const double c = s.constant.empty() ? 0 : s.constant[s.constant.size() == 1 ? 0 : column];
    Interval r;
    switch (s.op) {
        case Op::add: r = {down(x.lo + c), up(x.hi + c)}; break;
        case Op::subtract: r = {down(x.lo - c), up(x.hi - c)}; break;
        case Op::subtract_from: r = {down(c - x.hi), up(c - x.lo)}; break;
        case Op::multiply: r = product(x, c); break;
        case Op::divide:
            if (c == 0) return {-kInf, kInf};
            r = product(x, 1 / c), r = widened(r, 0x1p-52);  // 1 / c is itself rounded
            break;
        case Op::relu: return {std::max(x.lo, 0.0), std::max(x.hi, 0.0)};  // exact in float32
        case Op::leaky_relu: {  // monotone only for a slope >= 0: 0 is an extreme where the sign turns
            const auto f = [&](double v) { return v < 0 ? v * s.alpha : v; };
            const double zero = x.lo < 0 && x.hi > 0 ? 0 : f(x.lo);
            r = {down(std::min({f(x.lo), f(x.hi), zero})), up(std::max({f(x.lo), f(x.hi), zero}))};
            break;
        }
        case Op::clip: return {std::clamp(x.lo, double{s.alpha}, double{s.beta}),
                               std::clamp(x.hi, double{s.alpha}, double{s.beta})};  // exact
        case Op::tanh:
            return widened(widened(monotone(x, std::tanh), 0x1p-50), kTanhUlps * kUnit * 2, kTiny);
        case Op::sigmoid: {
            const auto f = [](double v) { return 1 / (1 + std::exp(-v)); };
            return widened(widened({f(x.lo), f(x.hi)}, 0x1p-50), kSigmoidUlps * kUnit * 2, kTiny);
        }
        case Op::gemm: break;
    }
    return widened(r, kUnit, kTiny);  // one float32 rounding
}

}  // namespace

std::vector<Interval> output_bounds(const DenseNetwork& net, std::vector<Interval> x) {
    for (const DenseStep& s : net.steps) {
        if (s.op == DenseStep::Op::gemm) {
            x = gemm(s, x);
            continue;
        }
        for (std::size_t i = 0; i < x.size(); ++i) x[i] = elementwise(s, x[i], i % s.in);
    }
    for (Interval& v : x)
        if (std::isnan(v.lo) || std::isnan(v.hi)) v = {-kInf, kInf};
    return x;
}

std::optional<std::size_t> certified_argmax(const std::vector<Interval>& outputs, double margin) {
    for (std::size_t a = 0; a < outputs.size(); ++a) {
        bool wins = true;
        for (std::size_t b = 0; b < outputs.size() && wins; ++b)
            wins = b == a || outputs[a].lo - margin > outputs[b].hi;
        if (wins) return a;
    }
    return std::nullopt;
}

}  // namespace rrcf
