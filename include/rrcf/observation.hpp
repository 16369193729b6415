#pragma once
// How a state becomes a network's input: the encoding of the observation
// vector, the tensor names, and how an action is read off the output.
#include <cstddef>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "rrcf/space.hpp"

namespace rrcf {

enum class Encoding {
    one_hot_index,    // one-hot of length |S| at the state index (Gymnasium Discrete)
    factors,          // one number per factor: value * scale + offset
    one_hot_factors,  // one one-hot block per factor, concatenated
    template_slots,   // a constant vector with factor values written into slots
};
inline constexpr Named<Encoding> kEncodingNames[] = {{Encoding::one_hot_index, "one_hot_index"},
                                                     {Encoding::factors, "factors"},
                                                     {Encoding::one_hot_factors, "one_hot_factors"},
                                                     {Encoding::template_slots, "template"}};
constexpr NameTable<Encoding> names_of(Encoding) { return {"encoding", kEncodingNames}; }

enum class ActionFrom { argmax, value };
inline constexpr Named<ActionFrom> kActionFromNames[] = {{ActionFrom::argmax, "argmax"}, {ActionFrom::value, "value"}};
constexpr NameTable<ActionFrom> names_of(ActionFrom) { return {"action_from", kActionFromNames}; }

// One layer of observation settings as written in YAML (the spec's
// `observation:`, a policy side-car, flags); unset keys fall through.
struct ObservationConfig {
    std::optional<std::string> input, output, dtype;
    std::optional<Encoding> encoding;
    std::optional<ActionFrom> action_from;
    std::optional<std::vector<double>> scale, offset;                       // per factor
    std::optional<std::vector<double>> base;                                // template
    std::optional<std::vector<std::pair<std::size_t, std::size_t>>> slots;  // (factor, position)
};

// Later layers override earlier ones key by key.
ObservationConfig merge(const ObservationConfig& lower, const ObservationConfig& upper);

struct Observation {
    std::string input;   // "" = the network's first input
    std::string output;  // "" = the network's first output
    Encoding encoding = Encoding::one_hot_index;
    ActionFrom action_from = ActionFrom::argmax;
    std::vector<double> scale, offset;  // one per factor
    std::vector<double> base;
    std::vector<std::pair<std::size_t, std::size_t>> slots;
};

// Fills defaults and checks the settings against the space; throws
// std::invalid_argument with a message fit for the user. The encoding has no
// default (a guessed one answers silently wrong): it must be set.
Observation resolve(const ObservationConfig& config, const Space& space);

std::size_t observation_size(const Observation& obs, const Space& space);
// Writes the observation of state s into row[0 .. observation_size).
void encode(const Observation& obs, const Space& space, StateIndex s, float* row);

}  // namespace rrcf
