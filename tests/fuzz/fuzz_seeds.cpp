// libFuzzer target: the seed-list reader (CSV, JSON Lines, --state lines).
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_common.hpp"
#include "rrcf/error.hpp"
#include "rrcf/seeds.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    try {
        for (const rrcf::Seed& s :
             rrcf::parse_seeds(fuzz_spec().space, std::string(reinterpret_cast<const char*>(data), size), "seeds"))
            if (s.state && *s.state >= fuzz_spec().space.size) __builtin_trap();
    } catch (const rrcf::Error& e) {
        fuzz_last_error() = e.one_line();
    }
    return 0;
}
