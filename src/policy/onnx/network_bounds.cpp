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

// At least one double step down or up (nextafter, without its cost): |x| * 2^-52
// is at least x's spacing (exact: a power of two), 2^-1074 covers 0 and the
// subnormals; an infinity stays put.
double down(double x) { return x == kInf ? x : x - (std::abs(x) * 0x1p-52 + 0x1p-1074); }
double up(double x) { return x == -kInf ? x : x + (std::abs(x) * 0x1p-52 + 0x1p-1074); }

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

// The worst relative error of a double sum of n rounded products: gamma_d(n + 1).
double gamma_double(std::size_t n) {
    const double nu = static_cast<double>(n + 1) * 0x1p-53;
    return nu < 0.5 ? up(nu / (1 - nu)) : kInf;
}

// y = alpha * (x W) + beta * c over the box, and the float32 rounding of it.
// The sums run in double at round-to-nearest, vectorized over the outputs;
// their own rounding (within gamma_d of the terms' magnitude) is added to the
// float32 rounding bound, so every output still lies inside.
std::vector<Interval> gemm(const DenseStep& s, const std::vector<Interval>& x) {
    const std::size_t n = s.in, m = s.out;
    for (const Interval& v : x)
        if (!std::isfinite(v.lo) || !std::isfinite(v.hi)) return std::vector<Interval>(m, {-kInf, kInf});
    std::vector<double> lo(m, 0.0), hi(m, 0.0), magnitude(m, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
        const double a = x[i].lo, b = x[i].hi, big = std::max(std::abs(a), std::abs(b));
        const float* w = s.weights.data() + i * m;
        for (std::size_t j = 0; j < m; ++j) {
            const double wj = w[j], p = wj * a, q = wj * b;
            lo[j] += p < q ? p : q;
            hi[j] += p < q ? q : p;
            magnitude[j] += std::abs(wj) * big;  // NaN or infinite with any weight that is: then proves nothing
        }
    }
    const double g = gamma_double(n);
    std::vector<Interval> y(m);
    for (std::size_t j = 0; j < m; ++j) {
        const double mag = up(up(magnitude[j] * up(1 + 2 * g)));  // at least the exact sum of the terms' sizes
        const double doubled = up(g * mag);
        Interval sum{down(lo[j] - doubled), up(hi[j] + doubled)};
        const double alpha = s.alpha, beta = s.beta, c = s.constant.empty() ? 0 : s.constant[j];
        Interval v = product(sum, alpha);
        const double bias = beta * c;
        v = {down(v.lo + down(bias)), up(v.hi + up(bias))};
        // float32: the sum's n roundings, alpha's, beta * c's and the final add's
        const double scale = up(up(mag * std::abs(alpha)) + std::abs(bias));
        const double error = up(gamma(n + 3) * scale);
        y[j] = {down(v.lo - error), up(v.hi + error)};
        if (std::isnan(mag)) y[j] = {-kInf, kInf};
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
