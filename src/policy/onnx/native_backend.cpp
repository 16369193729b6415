#include "policy/onnx/native_backend.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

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

// y[r][j] = sum over i = 0, 1, ... of x[r][i] * w[i][j], each term rounded and
// added in that order (no fused multiply-add: the same bits on every x86-64),
// whatever the row's place in the batch. Not OpenBLAS: its sgemm sums a row in
// an order that depends on where the row sits (on this EPYC, rows 6-11 of
// every 12 differ from rows 0-5 in the last bit), so a near-tie would take
// another action in another batch. A tile of 4 rows by 16 outputs is summed
// in registers (GCC's vector types: AVX2 where the machine has it, else SSE2).
using Floats8 = float __attribute__((vector_size(32)));
constexpr std::size_t kTileRows = 4, kTileOutputs = 16;

__attribute__((target_clones("avx2", "default"))) void product(const float* __restrict x, std::size_t rows,
                                                                 std::size_t in, const float* __restrict w,
                                                                 std::size_t out, float* __restrict y) {
    const std::size_t full_rows = rows - rows % kTileRows, full_outputs = out - out % kTileOutputs;
    for (std::size_t r = 0; r < full_rows; r += kTileRows)
        for (std::size_t j = 0; j < full_outputs; j += kTileOutputs) {
            Floats8 acc[kTileRows][2] = {};
            for (std::size_t i = 0; i < in; ++i) {
                Floats8 w0, w1;
                std::memcpy(&w0, w + i * out + j, sizeof w0);
                std::memcpy(&w1, w + i * out + j + 8, sizeof w1);
#pragma GCC unroll 8
                for (std::size_t k = 0; k < kTileRows; ++k) {
                    const float a = x[(r + k) * in + i];
                    acc[k][0] += a * w0;
                    acc[k][1] += a * w1;
                }
            }
            for (std::size_t k = 0; k < kTileRows; ++k) {
                std::memcpy(y + (r + k) * out + j, &acc[k][0], sizeof(Floats8));
                std::memcpy(y + (r + k) * out + j + 8, &acc[k][1], sizeof(Floats8));
            }
        }
    // The outputs past the tiles (all of a narrow layer's: a head of a few
    // actions), 8 rows at a time across the vector, in the same order.
    const std::size_t row_blocks = rows - rows % 8;
    std::vector<float> xt(in * 8);
    for (std::size_t r = 0; r < row_blocks && full_outputs < out; r += 8) {
        for (std::size_t i = 0; i < in; ++i)
            for (std::size_t k = 0; k < 8; ++k) xt[i * 8 + k] = x[(r + k) * in + i];
        for (std::size_t j = full_outputs; j < out; ++j) {
            Floats8 acc = {};
            for (std::size_t i = 0; i < in; ++i) {
                Floats8 column;
                std::memcpy(&column, xt.data() + i * 8, sizeof column);
                acc += column * w[i * out + j];
            }
            for (std::size_t k = 0; k < 8; ++k) y[(r + k) * out + j] = acc[k];
        }
    }
    // The rest, element by element in the same order.
    const auto one = [&](std::size_t r, std::size_t j) {
        float sum = 0.0f;
        for (std::size_t i = 0; i < in; ++i) sum += x[r * in + i] * w[i * out + j];
        y[r * out + j] = sum;
    };
    for (std::size_t r = row_blocks; r < full_rows; ++r)
        for (std::size_t j = full_outputs; j < out; ++j) one(r, j);
    for (std::size_t r = full_rows; r < rows; ++r)
        for (std::size_t j = 0; j < out; ++j) one(r, j);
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
    // y = alpha * x W + beta * c, row by row in the same order as multiply_sparse.
    void multiply(const DenseStep& s, std::size_t rows) {
        y_.resize(rows * s.out);
        product(x_.data(), rows, s.in, s.weights.data(), s.out, y_.data());
        finish(s, rows);
        std::swap(x_, y_);
    }
    void finish(const DenseStep& s, std::size_t rows) {
        for (std::size_t r = 0; r < rows; ++r) {
            float* y = y_.data() + r * s.out;
            for (std::size_t j = 0; j < s.out; ++j)
                y[j] = s.constant.empty() ? s.alpha * y[j] : s.alpha * y[j] + s.beta * s.constant[j];
        }
    }

    // One-hot inputs: at most one value in 16 is not zero. Either path gives
    // the same sums (a skipped term is 0 * w, adding nothing), so the choice,
    // made for the whole chunk, never changes a row's outputs.
    bool mostly_zero(std::size_t values) const {
        std::size_t nonzero = 0;
        for (std::size_t i = 0; i < values; ++i) nonzero += x_[i] != 0.0f;
        return nonzero * 16 <= values;
    }

    // The same product over the nonzero inputs only. With one nonzero per row
    // (one-hot) the sum is that one product, exactly as the dense sum gives it.
    void multiply_sparse(const DenseStep& s, std::size_t rows) {
        y_.assign(rows * s.out, 0.0f);
        for (std::size_t r = 0; r < rows; ++r) {
            float* y = y_.data() + r * s.out;
            for (std::size_t i = 0; i < s.in; ++i) {
                const float v = x_[r * s.in + i];
                if (v == 0.0f) continue;
                const float* w = s.weights.data() + i * s.out;
                for (std::size_t j = 0; j < s.out; ++j) y[j] += v * w[j];
            }
        }
        finish(s, rows);
        std::swap(x_, y_);
    }

    std::shared_ptr<const DenseNetwork> net_;
    std::vector<bool> sparse_ok_;     // per step
    std::vector<float> x_, y_;  // the rows before and after a matrix product
};

}  // namespace

std::unique_ptr<InferenceBackend> open_native_backend(std::shared_ptr<const DenseNetwork> net, unsigned runs_at_once) {
    (void)runs_at_once;  // each copy runs on its caller's thread
    return std::make_unique<NativeBackend>(std::move(net));
}

}  // namespace rrcf
