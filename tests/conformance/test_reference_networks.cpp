#include <catch2/catch.hpp>

#include "conformance.hpp"
#include "rrcf/policy_file.hpp"
#include "rrcf/spec.hpp"

using namespace rrcf;

TEST_CASE("through OpenCV DNN the reference DQNs give exactly their state-action maps", "[conformance]") {
    const Spec taxi = load_spec(std::string(RRCF_SOURCE_DIR) + "/configs/taxi-v3.yaml");
    auto all = [&](const std::string& path) {
        const auto policy = load_policy(taxi, identify_policy_file(path));
        std::vector<StateIndex> states(taxi.space.size);
        for (StateIndex s = 0; s < states.size(); ++s) states[s] = s;
        std::vector<ActionId> actions(states.size());
        policy->act(states, actions);
        return actions;
    };
    for (const std::string model : {"dqn-0", "dqn-100"}) {
        INFO(model);
        const auto mapped = all(test::reference_dir() + "/" + model + ".state_action_mapping.yaml");
        // The maps themselves, by their first entries (../shared/reference/taxi-v3/*.state_action_mapping.yaml).
        const std::vector<ActionId> first =
            model == "dqn-0" ? std::vector<ActionId>{2, 2, 1, 0, 0} : std::vector<ActionId>{3, 4, 4, 4, 0};
        CHECK(std::vector<ActionId>(mapped.begin(), mapped.begin() + 5) == first);
        CHECK(all(test::reference_dir() + "/" + model + ".onnx") == mapped);
    }
}
