#include "spec/observation_yaml.hpp"

#include <cmath>

namespace rrcf {

namespace {

// Observation vectors are one row of floats per state; past 2^24 (64 MiB a row)
// a value is a typo, not a network input.
constexpr std::uint64_t kMaxWidth = std::uint64_t{1} << 24;

double number(const yaml::Reader& r, const YAML::Node& node, const std::string& what) {
    if (node.IsScalar()) {
        try {
            std::size_t used = 0;
            const double v = std::stod(node.Scalar(), &used);
            if (used == node.Scalar().size() && std::isfinite(v)) return v;
        } catch (const std::exception&) {}
    }
    r.fail(node, what + " must be a finite number");
}

std::size_t factor_named(const yaml::Reader& r, const YAML::Node& key, const Space& space, const std::string& what) {
    const std::string name = key.IsScalar() ? key.Scalar() : "";
    for (std::size_t j = 0; j < space.factors.size(); ++j)
        if (space.factors[j].name == name) return j;
    std::string names;
    std::vector<std::string> list;
    for (const Factor& f : space.factors) names += (names.empty() ? "" : ", ") + f.name, list.push_back(f.name);
    r.fail(key, "unknown factor '" + name + "' in " + what, did_you_mean(name, list) + "factors: " + names);
}

// One number for every factor, a list of one number per factor, or a map
// factor -> number (others get `fallback`).
std::vector<double> per_factor(const yaml::Reader& r, const YAML::Node& node, const Space& space, double fallback,
                               const std::string& what) {
    std::vector<double> v(space.factors.size(), fallback);
    if (node.IsSequence()) {
        if (node.size() != space.factors.size())
            r.fail(node,
                   what + " lists " + std::to_string(node.size()) + " numbers for " +
                       std::to_string(space.factors.size()) + " factors",
                   "one number per factor in factor order, or a map {factor: number}");
        for (std::size_t j = 0; j < node.size(); ++j) v[j] = number(r, node[j], what);
    } else if (node.IsMap()) {
        for (const auto& kv : node) v[factor_named(r, kv.first, space, what)] = number(r, kv.second, what);
    } else {
        std::fill(v.begin(), v.end(), number(r, node, what));
    }
    return v;
}

// slots: {factor: position} or {factor: [position, ...]}, where a factor's
// value appears at several places of the vector; a position is written once.
std::vector<std::pair<std::size_t, std::size_t>> read_slots(const yaml::Reader& r, const YAML::Node& node,
                                                            const Space& space, const std::string& where) {
    r.require_map(node, where + " slots");
    std::vector<std::pair<std::size_t, std::size_t>> slots;
    for (const auto& kv : node) {
        const std::size_t factor = factor_named(r, kv.first, space, where + " slots");
        if (kv.second.IsSequence() && kv.second.size() == 0)
            r.fail(kv.second, where + " slot list is empty", "give one position or a list of positions");
        std::vector<YAML::Node> positions;
        if (kv.second.IsSequence())
            for (const YAML::Node& n : kv.second) positions.push_back(n);
        else
            positions.push_back(kv.second);
        for (const YAML::Node& n : positions) {
            const std::int64_t at = r.integer(n, where + " slot");
            if (at < 0 || static_cast<std::uint64_t>(at) >= kMaxWidth) r.fail(n, where + " slot must be in [0, 2^24)");
            for (const auto& [other, used] : slots)
                if (used == static_cast<std::size_t>(at))
                    r.fail(n,
                           where + " slot " + std::to_string(at) + " is given to '" + space.factors[other].name +
                               "' already",
                           "each position of the vector holds one factor's value");
            slots.emplace_back(factor, static_cast<std::size_t>(at));
        }
    }
    return slots;
}

}  // namespace

ObservationConfig read_observation(const yaml::Reader& r, const YAML::Node& node, const Space& space,
                                   const std::string& where) {
    r.require_map(node, where);
    r.only_keys(node,
                {"input", "output", "encoding", "dtype", "scale", "offset", "base", "size", "slots", "action_from"},
                where);
    ObservationConfig c;
    if (node["input"]) c.input = r.string(node["input"], where + " input");
    if (node["output"]) c.output = r.string(node["output"], where + " output");
    if (node["dtype"]) {
        c.dtype = r.string(node["dtype"], where + " dtype");
        if (*c.dtype != "float32")
            r.fail(node["dtype"], where + " dtype '" + *c.dtype + "' is not supported",
                   "the OpenCV backend feeds float32; write dtype: float32 or leave it out");
    }
    if (node["encoding"]) c.encoding = r.named<Encoding>(node["encoding"], where + " encoding");
    if (node["action_from"]) c.action_from = r.named<ActionFrom>(node["action_from"], where + " action_from");
    if (node["scale"]) c.scale = per_factor(r, node["scale"], space, 1.0, where + " scale");
    if (node["offset"]) c.offset = per_factor(r, node["offset"], space, 0.0, where + " offset");
    if (node["base"] && node["size"]) r.fail(node["size"], where + " has both 'base' and 'size'", "keep one");
    if (node["base"]) {
        r.require_sequence(node["base"], where + " base");
        std::vector<double> base;
        for (const YAML::Node& v : node["base"]) base.push_back(number(r, v, where + " base"));
        if (base.empty()) r.fail(node["base"], where + " base is empty");
        c.base = base;
    }
    if (node["size"]) {
        const std::uint64_t size = r.positive(node["size"], where + " size");
        if (size > kMaxWidth)
            r.fail(node["size"], where + " size " + std::to_string(size) + " is larger than 2^24",
                   "the size of one observation vector");
        c.base = std::vector<double>(size, 0.0);
    }
    if (node["slots"]) c.slots = read_slots(r, node["slots"], space, where);
    return c;
}

}  // namespace rrcf
