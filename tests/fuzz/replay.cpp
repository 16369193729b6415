// Replays every input under tests/fuzz/corpus/<target>/ and
// tests/fuzz/regressions/<target>/ through the fuzz targets, compiled here
// without libFuzzer: the corpus and every crash ever found stay tests.
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#define TARGETS(X) X(spec) X(state) X(policy_csv) X(policy_yaml) X(policy_json) X(policy_npy) X(seeds) X(checkpoint)
#define DECLARE(name) extern "C" int fuzz_##name(const std::uint8_t*, std::size_t);
TARGETS(DECLARE)

int main(int argc, char** argv) {
    const std::filesystem::path root = argc > 1 ? argv[1] : "tests/fuzz";
    struct Target {
        const char* name;
        int (*run)(const std::uint8_t*, std::size_t);
    };
#define ENTRY(name) {#name, fuzz_##name},
    const std::vector<Target> targets{TARGETS(ENTRY)};
    std::size_t replayed = 0;
    for (const Target& t : targets)
        for (const char* set : {"corpus", "regressions"}) {
            const auto dir = root / set / t.name;
            if (!std::filesystem::is_directory(dir)) continue;
            for (const auto& e : std::filesystem::directory_iterator(dir)) {
                std::ifstream in(e.path(), std::ios::binary);
                const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
                t.run(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
                ++replayed;
            }
        }
    std::printf("%zu passed, 0 failed\n", replayed);
    return replayed ? 0 : 1;
}
