#pragma once
// A factored state space: ordered factors, each with a finite domain, the
// factored distance between states, and the unit perturbations between them.
//
// A state is addressed by its row-major mixed-radix index over the factors in
// declared order (the last factor varies fastest); a factor's value inside a
// state is its *position* 0..size-1 in the factor's domain.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "rrcf/names.hpp"

namespace rrcf {

using StateIndex = std::uint64_t;
using Distance = std::uint64_t;
using ActionId = std::int32_t;
// The most actions a spec may declare: the answer cache keeps each answer in 16
// bits beside its two negative marks (not asked, being asked), and a space of
// more discrete actions than this is no policy anyone explains state by state.
inline constexpr std::size_t kMaxActions = 32767;
// The most factors: every factor worth perturbing has two values or more, so a
// space of 2^63 states has at most 63 of them.
inline constexpr std::size_t kMaxFactors = 64;
using Positions = std::vector<std::uint64_t>;  // one position per factor

enum class FactorKind { numeric, categorical, cyclic };
inline constexpr Named<FactorKind> kFactorKindNames[] = {{FactorKind::numeric, "numeric"},
                                                         {FactorKind::categorical, "categorical"},
                                                         {FactorKind::cyclic, "cyclic"},
                                                         {FactorKind::categorical, "symbolic"}};
constexpr NameTable<FactorKind> names_of(FactorKind) { return {"kind", kFactorKindNames}; }

enum class Metric { hybrid, manhattan, hamming };
inline constexpr Named<Metric> kMetricNames[] = {
    {Metric::hybrid, "hybrid"}, {Metric::manhattan, "manhattan"}, {Metric::hamming, "hamming"}};
constexpr NameTable<Metric> names_of(Metric) { return {"distance", kMetricNames}; }

struct Factor {
    std::string name;
    FactorKind kind = FactorKind::numeric;
    std::int64_t lo = 0;              // numeric: the value at position 0
    std::uint64_t size = 0;           // number of values in the domain
    std::vector<std::string> labels;  // categorical/cyclic labels; empty = integers
    std::uint64_t weight = 1;         // multiplies this factor's distance term
    bool frozen = false;              // never perturbed
};

struct Space {
    std::vector<Factor> factors;
    Metric metric = Metric::hybrid;
    // Derived by make_space.
    std::vector<FactorKind> metric_kinds;  // kind as the metric sees it (manhattan/hamming override)
    std::vector<StateIndex> strides;
    StateIndex size = 0;  // number of states
};

// Validates the factors (non-empty domains, positive weights, unique names, a
// product that fits 63 bits) and derives strides; throws std::invalid_argument.
Space make_space(std::vector<Factor> factors, Metric metric);

inline std::uint64_t position(const Space& space, StateIndex s, std::size_t factor) {
    return (s / space.strides[factor]) % space.factors[factor].size;
}
Positions positions_of(const Space& space, StateIndex s);
StateIndex state_index(const Space& space, std::span<const std::uint64_t> positions);

// The distance term of one factor between two positions (weight included).
inline Distance factor_distance(const Space& space, std::size_t j, std::uint64_t a, std::uint64_t b) {
    if (a == b) return 0;
    const std::uint64_t delta = a > b ? a - b : b - a;
    const std::uint64_t w = space.factors[j].weight;
    switch (space.metric_kinds[j]) {
        case FactorKind::numeric: return w * delta;
        case FactorKind::categorical: return w;
        case FactorKind::cyclic: {
            const std::uint64_t n = space.factors[j].size;
            return w * (delta < n - delta ? delta : n - delta);
        }
    }
    return 0;
}
Distance distance(const Space& space, StateIndex a, StateIndex b);

// Whether a unit perturbation may change factor f: not frozen, more than one value.
inline bool perturbable(const Factor& f) { return !f.frozen && f.size > 1; }

// The largest distance a single unit perturbation can add (the largest weight of
// a perturbable factor); 0 when every factor is frozen or has one value.
Distance max_step(const Space& space);

// Calls visit(t, j, p, q) for every state t one unit perturbation away from s,
// where factor j moves from position p to q: numeric +-1 inside the range,
// categorical any other value, cyclic +-1 mod n. Frozen factors are never
// perturbed. Pure index arithmetic, one division per factor, no allocation.
template <class Visit>
inline __attribute__((always_inline)) void for_each_neighbour(const Space& space, StateIndex s, Visit&& visit) {
    StateIndex rest = s;
    for (std::size_t j = space.factors.size(); j-- > 0;) {
        const Factor& f = space.factors[j];
        const std::uint64_t next = rest / f.size;
        const std::uint64_t p = rest - next * f.size;
        rest = next;
        if (!perturbable(f)) continue;
        const StateIndex stride = space.strides[j];
        const StateIndex base = s - p * stride;
        switch (space.metric_kinds[j]) {
            case FactorKind::numeric:
                if (p > 0) visit(s - stride, j, p, p - 1);
                if (p + 1 < f.size) visit(s + stride, j, p, p + 1);
                break;
            case FactorKind::categorical:
                for (std::uint64_t q = 0; q < f.size; ++q)
                    if (q != p) visit(base + q * stride, j, p, q);
                break;
            case FactorKind::cyclic: {
                const std::uint64_t up = p + 1 == f.size ? 0 : p + 1;
                const std::uint64_t down = p == 0 ? f.size - 1 : p - 1;
                visit(base + up * stride, j, p, up);
                if (down != up) visit(base + down * stride, j, p, down);
                break;
            }
        }
    }
}

// The text of one factor value: the label when declared, else the integer value.
std::string value_text(const Factor& factor, std::uint64_t position);
// "(x=0,y=1,P=Y,D=G)"
std::string state_text(const Space& space, StateIndex s);

}  // namespace rrcf
