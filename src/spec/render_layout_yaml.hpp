#pragma once
// Reading the spec's `render:` block (private to src/).
#include "rrcf/render_layout.hpp"
#include "spec/yaml_util.hpp"

namespace rrcf {

// Factors by name from `space`, arrows by action name from `actions`; throws
// rrcf::Error at the node's line.
RenderLayout read_render(const yaml::Reader& r, const YAML::Node& node, const Space& space,
                         const std::vector<std::string>& actions);

}  // namespace rrcf
