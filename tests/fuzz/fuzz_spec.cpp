// libFuzzer target: the spec loader on arbitrary bytes.
#include <cstddef>
#include <cstdint>
#include <string>

#include "rrcf/error.hpp"
#include "rrcf/spec.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    try {
        rrcf::parse_spec(std::string(reinterpret_cast<const char*>(data), size), "fuzz.yaml");
    } catch (const rrcf::Error&) {
    }
    return 0;
}
