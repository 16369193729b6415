#pragma once
// Reading an observation block (spec `observation:` or a policy side-car).
#include "rrcf/observation.hpp"
#include "spec/yaml_util.hpp"

namespace rrcf {

ObservationConfig read_observation(const yaml::Reader& r, const YAML::Node& node, const Space& space,
                                   const std::string& where);

}  // namespace rrcf
