// Replays every input under tests/fuzz/corpus/<target>/ and
// tests/fuzz/regressions/<target>/ through the fuzz targets, compiled here
// without libFuzzer: the corpus and every crash ever found stay tests.
//
// It fails when a target's corpus is missing or empty, and when a probe shows a
// target did not reach its own loader: each target gets one input that only
// its loader rejects, and the error it caught must be that loader's.
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "fuzz_common.hpp"

#define TARGETS(X)                                                                                         \
    X(spec)                                                                                                \
    X(state) X(policy_csv) X(policy_yaml) X(policy_json) X(policy_npy) X(seeds) X(checkpoint) X(onnx_info) \
        X(batch_files) X(report) X(process_protocol)
#define DECLARE(name) extern "C" int fuzz_##name(const std::uint8_t*, std::size_t);
TARGETS(DECLARE)

namespace {

struct Target {
    const char* name;
    int (*run)(const std::uint8_t*, std::size_t);
    const char* probe;     // an input only this target's loader rejects ...
    const char* expected;  // ... with an error containing this
};

#define ENTRY(name) {#name, fuzz_##name, nullptr, nullptr},
std::vector<Target> targets() {
    std::vector<Target> t{TARGETS(ENTRY)};
    const std::vector<std::pair<const char*, const char*>> probes = {
        {"name: x\n", "the spec has no 'factors'"},
        {"1,2", "state has 2 values, the spec has 3 factors"},
        {"x,c,h,act\n", ".csv:1: unknown column 'act'"},
        {"0: [1]\n", ".yaml:1: the action of state 0 must be a scalar"},
        {"{\"0\": [1]}", ".json:1: the action of state 0 must be a scalar"},
        {"NUMPY", ".npy: not a NumPy .npy file (bad magic)"},
        {"# nothing\n", "seeds: the seed list is empty"},
        {"rrcf.checkpoint/0\n", ".ckpt: not an rrcf checkpoint"},
        {"\x08\x07", "fuzz.onnx: not an ONNX model"},
        {"{}", ".batch.json: not an rrcf batch manifest"},
        {"{}", "fuzz.json: not an rrcf report"},
        {"{}\n", "answered the handshake with '{}'"},
    };
    for (std::size_t i = 0; i < t.size(); ++i) std::tie(t[i].probe, t[i].expected) = probes[i];
    return t;
}

std::vector<char> read_bytes(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace

int main(int argc, char** argv) {
    const std::filesystem::path root = argc > 1 ? argv[1] : "tests/fuzz";
    std::size_t replayed = 0, failed = 0;
    for (const Target& t : targets()) {
        std::size_t counts[2] = {0, 0};
        for (int set = 0; set < 2; ++set) {
            const auto dir = root / (set == 0 ? "corpus" : "regressions") / t.name;
            if (!std::filesystem::is_directory(dir)) continue;
            for (const auto& e : std::filesystem::directory_iterator(dir)) {
                const std::vector<char> bytes = read_bytes(e.path());
                t.run(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
                ++counts[set];
            }
        }
        fuzz_last_error().clear();
        const std::string probe = t.probe;
        t.run(reinterpret_cast<const std::uint8_t*>(probe.data()), probe.size());
        const bool reached = fuzz_last_error().find(t.expected) != std::string::npos;
        const bool ok = counts[0] > 0 && reached;
        std::printf("%s %-12s %zu corpus, %zu regressions, probe %s\n", ok ? "ok  " : "FAIL", t.name, counts[0],
                    counts[1], reached ? "reached its loader" : ("missed: '" + fuzz_last_error() + "'").c_str());
        if (counts[0] == 0) std::printf("     %s: no corpus in %s\n", t.name, (root / "corpus" / t.name).c_str());
        replayed += counts[0] + counts[1];
        failed += ok ? 0 : 1;
    }
    for (const char* ext : {".csv", ".yaml", ".json", ".npy", ".ckpt", ".batch.json"})  // the targets' input files
        std::filesystem::remove("/tmp/rrcf-fuzz-" + std::to_string(::getpid()) + ext);
    std::printf("%zu inputs replayed; %zu passed, %zu failed\n", replayed, targets().size() - failed, failed);
    return failed ? 1 : 0;
}
