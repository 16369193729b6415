#include "policy/onnx/native_backend.hpp"

#include <cblas.h>

#include <algorithm>
#include <cmath>

namespace rrcf {

namespace {

// Rows per pass through the chain: the widest layer's rows stay in the L2 cache.
constexpr std::size_t kChunkRows = 256;

// One elementwise step over rows `width` wide: f(value, column).
template <class F>
void each_value(std::vector<float>& x, std::size_t width, F&& f) {
    for (std::size_t row = 0; row < x.size(); row += width)
        for (std::size_t j = 0; j < width; ++j) x[row + j] = f(x[row + j], j);
}

// The activations keep NaN a NaN (x < 0 is false for NaN), so that a NaN output
// is refused as it is under OpenCV.
void activate(const DenseStep& s, std::vector<float>& x) {
    using Op = DenseStep::Op;
    switch (s.op) {
        case Op::relu:
            for (float& v : x) v = v < 0 ? 0.0f : v;
            break;
        case Op::leaky_relu:
            for (float& v : x) v = v < 0 ? s.alpha * v : v;
            break;
        case Op::tanh:
            for (float& v : x) v = std::tanh(v);
            break;
        case Op::sigmoid:
            for (float& v : x) v = 1.0f / (1.0f + std::exp(-v));
            break;
        case Op::clip:
            for (float& v : x) v = v < s.alpha ? s.alpha : (v > s.beta ? s.beta : v);
            break;
        default: break;
    }
}

void combine(const DenseStep& s, std::vector<float>& x) {
    using Op = DenseStep::Op;
    const std::vector<float>& c = s.constant;
    const bool one = c.size() == 1;
    const auto at = [&](std::size_t column) { return one ? c[0] : c[column]; };
    switch (s.op) {
        case Op::add: each_value(x, s.in, [&](float v, std::size_t j) { return v + at(j); }); break;
        case Op::subtract: each_value(x, s.in, [&](float v, std::size_t j) { return v - at(j); }); break;
        case Op::subtract_from: each_value(x, s.in, [&](float v, std::size_t j) { return at(j) - v; }); break;
        case Op::multiply: each_value(x, s.in, [&](float v, std::size_t j) { return v * at(j); }); break;
        case Op::divide: each_value(x, s.in, [&](float v, std::size_t j) { return v / at(j); }); break;
        default: activate(s, x);
    }
}

// Whether a product may skip the zeros of its input: only when every weight is
// finite (0 * inf is NaN, which skipping would hide).
bool finite(const std::vector<float>& weights) {
    return std::all_of(weights.begin(), weights.end(), [](float w) { return std::isfinite(w); });
}

class NativeBackend final : public InferenceBackend {
public:
    explicit NativeBackend(std::shared_ptr<const DenseNetwork> net) : net_(std::move(net)) {
        for (const DenseStep& s : net_->steps) sparse_ok_.push_back(s.op == DenseStep::Op::gemm && finite(s.weights));
    }

    std::unique_ptr<InferenceBackend> copy() const override { return std::make_unique<NativeBackend>(net_); }

    Tensor run(const float* input, std::size_t rows, std::size_t width) override {
        Tensor t;
        t.shape = {static_cast<int>(rows)};
        t.shape.insert(t.shape.end(), net_->row_shape.begin(), net_->row_shape.end());
        for (std::size_t first = 0; first < rows; first += kChunkRows) {
            const std::size_t n = std::min(kChunkRows, rows - first);
            x_.assign(input + first * width, input + (first + n) * width);
            for (std::size_t k = 0; k < net_->steps.size(); ++k) {
                const DenseStep& s = net_->steps[k];
                if (s.op != DenseStep::Op::gemm)
                    combine(s, x_);
                else if (sparse_ok_[k] && mostly_zero(n * s.in))
                    multiply_sparse(s, n);
                else
                    multiply(s, n);
            }
            t.data.insert(t.data.end(), x_.begin(), x_.end());
        }
        return t;
    }

private:
    // y = alpha * x W + beta * c: y starts as c on every row, sgemm adds the product.
    void multiply(const DenseStep& s, std::size_t rows) {
        y_.resize(rows * s.out);
        const bool bias = !s.constant.empty();
        if (bias)
            for (std::size_t i = 0; i < rows; ++i)
                std::copy(s.constant.begin(), s.constant.end(), y_.begin() + i * s.out);
        if (rows && s.out && s.in)
            cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, static_cast<int>(rows), static_cast<int>(s.out),
                        static_cast<int>(s.in), s.alpha, x_.data(), static_cast<int>(s.in), s.weights.data(),
                        static_cast<int>(s.out), bias ? s.beta : 0.0f, y_.data(), static_cast<int>(s.out));
        else
            for (float& v : y_) v = bias ? s.beta * v : 0.0f;
        std::swap(x_, y_);
    }

    // One-hot inputs: at most one value in 16 is not zero.
    bool mostly_zero(std::size_t values) const {
        std::size_t nonzero = 0;
        for (std::size_t i = 0; i < values; ++i) nonzero += x_[i] != 0.0f;
        return nonzero * 16 <= values;
    }

    // The same product over the nonzero inputs only. With one nonzero per row
    // (one-hot) the sum is that one product, exactly as the dense sum gives it.
    void multiply_sparse(const DenseStep& s, std::size_t rows) {
        y_.resize(rows * s.out);
        sum_.resize(s.out);
        for (std::size_t r = 0; r < rows; ++r) {
            std::fill(sum_.begin(), sum_.end(), 0.0f);
            for (std::size_t i = 0; i < s.in; ++i) {
                const float v = x_[r * s.in + i];
                if (v == 0.0f) continue;
                const float* w = s.weights.data() + i * s.out;
                for (std::size_t j = 0; j < s.out; ++j) sum_[j] += v * w[j];
            }
            float* y = y_.data() + r * s.out;
            for (std::size_t j = 0; j < s.out; ++j)
                y[j] = s.constant.empty() ? s.alpha * sum_[j] : s.alpha * sum_[j] + s.beta * s.constant[j];
        }
        std::swap(x_, y_);
    }

    std::shared_ptr<const DenseNetwork> net_;
    std::vector<bool> sparse_ok_;     // per step
    std::vector<float> x_, y_, sum_;  // the rows before and after a matrix product; one row's sums
};

}  // namespace

std::unique_ptr<InferenceBackend> open_native_backend(std::shared_ptr<const DenseNetwork> net, unsigned runs_at_once) {
    if (runs_at_once > 1) openblas_set_num_threads(1);
    return std::make_unique<NativeBackend>(std::move(net));
}

}  // namespace rrcf
