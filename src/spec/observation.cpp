#include "rrcf/observation.hpp"

#include <algorithm>
#include <stdexcept>

namespace rrcf {

ObservationConfig merge(const ObservationConfig& lower, const ObservationConfig& upper) {
    ObservationConfig m = lower;
    auto take = [](auto& into, const auto& from) {
        if (from) into = from;
    };
    take(m.input, upper.input);
    take(m.output, upper.output);
    take(m.dtype, upper.dtype);
    take(m.encoding, upper.encoding);
    take(m.action_from, upper.action_from);
    take(m.scale, upper.scale);
    take(m.offset, upper.offset);
    take(m.base, upper.base);
    take(m.slots, upper.slots);
    return m;
}

namespace {
// The number a factor contributes: numeric value, else the position.
double factor_number(const Space& space, std::size_t j, std::uint64_t p) {
    const Factor& f = space.factors[j];
    return f.kind == FactorKind::numeric ? static_cast<double>(f.lo + static_cast<std::int64_t>(p))
                                         : static_cast<double>(p);
}
}  // namespace

Observation resolve(const ObservationConfig& c, const Space& space) {
    Observation o;
    o.input = c.input.value_or("");
    o.output = c.output.value_or("");
    if (!c.encoding)
        throw std::invalid_argument(
            "no observation encoding is declared for the network (not in the spec's observation:, not in a "
            "side-car, not by --encoding), and rrcf does not guess one");
    o.encoding = *c.encoding;
    o.action_from = c.action_from.value_or(ActionFrom::argmax);
    if (c.dtype && *c.dtype != "float32")
        throw std::invalid_argument("dtype '" + *c.dtype + "' is not supported (the OpenCV backend feeds float32)");
    const std::size_t k = space.factors.size();
    o.scale = c.scale.value_or(std::vector<double>(k, 1.0));
    o.offset = c.offset.value_or(std::vector<double>(k, 0.0));
    if (o.encoding == Encoding::template_slots) {
        if (!c.base) throw std::invalid_argument("the template encoding needs 'base' (or 'size')");
        if (!c.slots || c.slots->empty()) throw std::invalid_argument("the template encoding needs 'slots'");
        o.base = *c.base;
        o.slots = *c.slots;
        for (const auto& [factor, slot] : o.slots)
            if (slot >= o.base.size())
                throw std::invalid_argument("slot " + std::to_string(slot) + " of factor '" +
                                            space.factors[factor].name + "' is outside the template of size " +
                                            std::to_string(o.base.size()));
    } else if (c.base || c.slots) {
        throw std::invalid_argument("'base', 'size' and 'slots' belong to the template encoding");
    }
    if (o.encoding == Encoding::one_hot_index && space.size > (StateIndex{1} << 31))
        throw std::invalid_argument("one_hot_index needs a vector of " + std::to_string(space.size) +
                                    " floats per state; use the factors or one_hot_factors encoding");
    return o;
}

std::size_t observation_size(const Observation& o, const Space& space) {
    switch (o.encoding) {
        case Encoding::one_hot_index: return static_cast<std::size_t>(space.size);
        case Encoding::factors: return space.factors.size();
        case Encoding::one_hot_factors: {
            std::size_t n = 0;
            for (const Factor& f : space.factors) n += static_cast<std::size_t>(f.size);
            return n;
        }
        case Encoding::template_slots: return o.base.size();
    }
    return 0;
}

void encode(const Observation& o, const Space& space, StateIndex s, float* row) {
    const std::size_t k = space.factors.size();
    switch (o.encoding) {
        case Encoding::one_hot_index:
            std::fill(row, row + space.size, 0.0f);
            row[s] = 1.0f;
            return;
        case Encoding::factors:
            for (std::size_t j = 0; j < k; ++j)
                row[j] = static_cast<float>(factor_number(space, j, position(space, s, j)) * o.scale[j] + o.offset[j]);
            return;
        case Encoding::one_hot_factors: {
            std::size_t at = 0;
            for (std::size_t j = 0; j < k; ++j) {
                const std::size_t n = static_cast<std::size_t>(space.factors[j].size);
                std::fill(row + at, row + at + n, 0.0f);
                row[at + position(space, s, j)] = 1.0f;
                at += n;
            }
            return;
        }
        case Encoding::template_slots:
            for (std::size_t i = 0; i < o.base.size(); ++i) row[i] = static_cast<float>(o.base[i]);
            for (const auto& [j, slot] : o.slots)
                row[slot] =
                    static_cast<float>(factor_number(space, j, position(space, s, j)) * o.scale[j] + o.offset[j]);
            return;
    }
}

}  // namespace rrcf
