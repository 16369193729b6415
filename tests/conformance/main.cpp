// Conformance with the thesis' reference implementation (../shared/reference,
// or $RRCF_SHARED/reference). Exits 77, which ctest reports as skipped, when
// that folder is absent; in CI (CI=true) its absence is a failure.
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

#include <cstdlib>
#include <filesystem>
#include <iostream>

#include "conformance.hpp"

std::string rrcf::test::reference_dir() {
    const char* env = std::getenv("RRCF_SHARED");
    return std::string(env ? env : RRCF_SHARED_DIR) + "/reference/taxi-v3";
}

int main(int argc, char** argv) {
    if (!std::filesystem::is_directory(rrcf::test::reference_dir())) {
        const char* ci = std::getenv("CI");
        const bool required = ci && std::string(ci) == "true";
        std::cout << (required ? "FAIL: " : "skipped: ") << "reference data " << rrcf::test::reference_dir()
                  << " is absent (it lives in ../shared beside the project; set RRCF_SHARED)\n";
        return required ? 1 : 77;
    }
    return Catch::Session().run(argc, argv);
}
