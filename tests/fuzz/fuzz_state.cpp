// libFuzzer target: the --state parser.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_common.hpp"
#include "rrcf/error.hpp"
#include "rrcf/state.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    try {
        const rrcf::StateIndex s =
            rrcf::parse_state(fuzz_spec().space, std::string(reinterpret_cast<const char*>(data), size), "--state");
        if (s >= fuzz_spec().space.size) __builtin_trap();
    } catch (const rrcf::Error& e) {
        fuzz_last_error() = e.one_line();
    }
    return 0;
}
