#pragma once
// Shared by the fuzz targets: a fixed small spec, and a file holding the input.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <string>

#include "rrcf/spec.hpp"

inline const rrcf::Spec& fuzz_spec() {
    static const rrcf::Spec spec = rrcf::parse_spec(
        "name: f\nfactors:\n  - {name: x, kind: numeric, range: [-1, 2]}\n"
        "  - {name: c, kind: categorical, values: [r, g, b]}\n  - {name: h, kind: cyclic, size: 4}\n"
        "actions: [A, B, C]\n",
        "fuzz-spec.yaml");
    return spec;
}

// The last error a target caught: the replay checks each target reached its own loader.
inline std::string& fuzz_last_error() {
    static std::string error;
    return error;
}

// The loaders read files: the input goes to one, named with the format's extension
// (one file per extension: the loader is chosen by it).
inline std::string fuzz_file(const std::uint8_t* data, std::size_t size, const char* extension) {
    const std::string path = "/tmp/rrcf-fuzz-" + std::to_string(::getpid()) + extension;
    std::FILE* f = std::fopen(path.c_str(), "wb");
    std::fwrite(data, 1, size, f);
    std::fclose(f);
    return path;
}

#include <vector>

#include "rrcf/error.hpp"
#include "rrcf/policy_file.hpp"

// Loads the input as a policy table of the given extension and asks it for
// every state; any action outside the declared three is a bug.
inline int fuzz_policy(const std::uint8_t* data, std::size_t size, const char* extension) {
    const rrcf::Spec& spec = fuzz_spec();
    try {
        const auto policy = rrcf::load_policy(spec, rrcf::identify_policy_file(fuzz_file(data, size, extension)));
        std::vector<rrcf::StateIndex> states(spec.space.size);
        for (rrcf::StateIndex s = 0; s < states.size(); ++s) states[s] = s;
        std::vector<rrcf::ActionId> actions(states.size());
        policy->act(states, actions);
        for (rrcf::ActionId a : actions)
            if (a < 0 || a >= 3) __builtin_trap();
    } catch (const rrcf::Error& e) {
        fuzz_last_error() = e.one_line();
    }
    return 0;
}
