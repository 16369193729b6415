// libFuzzer target: the .json policy loader, and asking it for every state.
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    return fuzz_policy(data, size, ".json");
}
