#pragma once
// What a network policy looks like once loaded: the observation it is fed
// (resolved from the spec, the side-car and flags), its tensors and shapes.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "rrcf/observation.hpp"

namespace rrcf {

struct NetworkSummary {
    Observation observation;
    std::size_t encoding_size = 0;
    std::string input, output, input_shape, output_shape, input_type, output_type;
    std::optional<std::int64_t> output_width;  // when the graph declares it
    std::string backend;                        // the runtime chosen (opencv, native)
    std::string backend_note;                   // why auto chose opencv: the first node that is not dense
};

}  // namespace rrcf
