// libFuzzer target: the .npy policy loader, and asking it for every state.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "fuzz_common.hpp"
#include "rrcf/error.hpp"
#include "rrcf/policy_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const rrcf::Spec& spec = fuzz_spec();
    try {
        const auto policy = rrcf::load_policy(spec, rrcf::identify_policy_file(fuzz_file(data, size, ".npy")));
        std::vector<rrcf::StateIndex> states(spec.space.size);
        for (rrcf::StateIndex s = 0; s < states.size(); ++s) states[s] = s;
        std::vector<rrcf::ActionId> actions(states.size());
        policy->act(states, actions);
        for (rrcf::ActionId a : actions)
            if (a < 0 || a >= 3) __builtin_trap();
    } catch (const rrcf::Error&) {
    }
    return 0;
}
