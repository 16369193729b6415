#pragma once
// A spec: the YAML file that declares a state space, its actions and its metric.
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "rrcf/observation.hpp"
#include "rrcf/render_layout.hpp"
#include "rrcf/space.hpp"
#include "rrcf/validity.hpp"

namespace rrcf {

struct Spec {
    std::string path;  // the file it came from ("" when built in code)
    std::string name;
    Space space;
    std::vector<std::string> actions;    // labels; the index is the action id
    std::vector<std::string> agents;     // Markov games: the agents (empty = one agent, unnamed)
    Validity validity;                   // constraints and forbidden assignments (all valid when empty)
    ObservationConfig observation;       // how the state feeds a network (ONNX policies)
    std::optional<RenderLayout> render;  // how states map to a picture
};

// Reads and validates a spec; throws rrcf::Error with the file, line and key.
Spec load_spec(const std::string& path);
// Same, from YAML text (`source` names it in errors).
Spec parse_spec(const std::string& yaml, const std::string& source);

// An action given as a label or an index; throws rrcf::Error naming `source`.
ActionId action_id(const Spec& spec, std::string_view token, const std::string& source);

// Markov games: the agent named (or numbered) by `text` (a --agent value);
// nullopt for a spec without agents and no --agent, 0 for a one-agent spec.
// Throws rrcf::Error("--agent") for an unknown agent, for --agent on a spec
// without agents, and for a spec of several agents without one: whose
// decision is explained is never a default.
std::optional<std::size_t> agent_index(const Spec& spec, const std::string& text);

}  // namespace rrcf
