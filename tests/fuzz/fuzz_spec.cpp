// libFuzzer target: the spec loader on arbitrary bytes; when a small spec
// loads, its constraints (muParser) are evaluated on every state.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_common.hpp"
#include "rrcf/error.hpp"
#include "rrcf/spec.hpp"
#include "rrcf/validity.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    try {
        const rrcf::Spec spec = rrcf::parse_spec(std::string(reinterpret_cast<const char*>(data), size), "fuzz.yaml");
        if (spec.space.size <= 4096)
            if (const auto filter = rrcf::make_state_filter(spec.space, spec.validity))
                for (rrcf::StateIndex s = 0; s < spec.space.size; ++s)
                    if (filter->valid(s) != !rrcf::invalid_reason(spec.space, spec.validity, s)) __builtin_trap();
    } catch (const rrcf::Error& e) {
        fuzz_last_error() = e.one_line();
    }
    return 0;
}
