// libFuzzer target: the report reader (render, diff, verify and batch --resume
// read through it) on arbitrary bytes, against the shared small spec.
#include <string>

#include "fuzz_common.hpp"
#include "rrcf/report_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    try {
        (void)rrcf::read_report(std::string(reinterpret_cast<const char*>(data), size), fuzz_spec(), "fuzz.json");
    } catch (const rrcf::Error& e) {
        fuzz_last_error() = e.one_line();
    }
    return 0;
}
