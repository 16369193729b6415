#include "rrcf/space.hpp"

#include <set>
#include <stdexcept>

namespace rrcf {

Space make_space(std::vector<Factor> factors, Metric metric) {
    if (factors.empty()) throw std::invalid_argument("a space needs at least one factor");
    Space space;
    space.metric = metric;
    std::set<std::string> names;
    for (const Factor& f : factors) {
        if (f.size == 0) throw std::invalid_argument("factor '" + f.name + "' has an empty domain");
        if (f.weight == 0) throw std::invalid_argument("factor '" + f.name + "' has weight 0");
        if (!f.labels.empty() && f.labels.size() != f.size)
            throw std::invalid_argument("factor '" + f.name + "' has labels for only part of its domain");
        if (!names.insert(f.name).second) throw std::invalid_argument("factor name '" + f.name + "' is used twice");
        FactorKind kind = f.kind;
        if (metric == Metric::manhattan) kind = FactorKind::numeric;
        if (metric == Metric::hamming) kind = FactorKind::categorical;
        space.metric_kinds.push_back(kind);
    }
    // Row-major: the last factor varies fastest.
    const std::size_t k = factors.size();
    space.strides.assign(k, 1);
    StateIndex size = 1;
    for (std::size_t j = k; j-- > 0;) {
        space.strides[j] = size;
        if (size > (StateIndex{1} << 63) / factors[j].size)
            throw std::invalid_argument("the space has more than 2^63 states");
        size *= factors[j].size;
    }
    space.size = size;
    // Distances must stay far from overflow: the largest possible distance fits 62 bits.
    std::uint64_t diameter = 0;
    for (const Factor& f : factors) {
        std::uint64_t term = 0;
        if (__builtin_mul_overflow(f.weight, f.size, &term) || __builtin_add_overflow(diameter, term, &diameter) ||
            (diameter >> 62))
            throw std::invalid_argument("weights times domain sizes exceed 2^62");
    }
    space.factors = std::move(factors);
    return space;
}

Positions positions_of(const Space& space, StateIndex s) {
    Positions p(space.factors.size());
    for (std::size_t j = 0; j < p.size(); ++j) p[j] = position(space, s, j);
    return p;
}

StateIndex state_index(const Space& space, std::span<const std::uint64_t> positions) {
    StateIndex s = 0;
    for (std::size_t j = 0; j < positions.size(); ++j) s += positions[j] * space.strides[j];
    return s;
}

Distance distance(const Space& space, StateIndex a, StateIndex b) {
    Distance d = 0;
    for (std::size_t j = 0; j < space.factors.size(); ++j)
        d += factor_distance(space, j, position(space, a, j), position(space, b, j));
    return d;
}

Distance max_step(const Space& space) {
    Distance m = 0;
    for (const Factor& f : space.factors)
        if (perturbable(f) && f.weight > m) m = f.weight;
    return m;
}

std::string value_text(const Factor& f, std::uint64_t p) {
    if (!f.labels.empty()) return f.labels[p];
    if (f.kind == FactorKind::numeric) return std::to_string(f.lo + static_cast<std::int64_t>(p));
    return std::to_string(p);
}

std::string state_text(const Space& space, StateIndex s) {
    std::string out = "(";
    for (std::size_t j = 0; j < space.factors.size(); ++j) {
        if (j) out += ",";
        out += space.factors[j].name + "=" + value_text(space.factors[j], position(space, s, j));
    }
    return out + ")";
}

}  // namespace rrcf
