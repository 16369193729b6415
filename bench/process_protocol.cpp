// The process-policy protocol's throughput: every state of a 2^22-state space
// asked once, BATCH at a time, through rrcf's process policy (and its cache),
// of a program given as exec:COMMAND. Prints states per second (the median of
// REPEATS runs, each with a fresh program).
// Usage: rrcf_bench_protocol 'exec:COMMAND' [BATCH] [REPEATS]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "rrcf/error.hpp"
#include "rrcf/policy_file.hpp"

int main(int argc, char** argv) {
    if (argc < 2) {
        std::fprintf(stderr, "usage: %s 'exec:COMMAND' [BATCH] [REPEATS]\n", argv[0]);
        return 2;
    }
    const std::size_t batch = argc > 2 ? std::strtoul(argv[2], nullptr, 10) : 1024;
    const int repeats = argc > 3 ? std::atoi(argv[3]) : 5;
    try {
        const rrcf::Spec spec = rrcf::parse_spec(
            "name: protocol-bench\n"
            "factors:\n"
            "  - {name: a, kind: numeric, range: [0, 63]}\n"
            "  - {name: b, kind: numeric, range: [0, 63]}\n"
            "  - {name: c, kind: numeric, range: [0, 31]}\n"
            "  - {name: d, kind: numeric, range: [0, 31]}\n"
            "actions: [x, y]\n",
            "bench");
        const rrcf::PolicyFile file = rrcf::identify_policy_file(argv[1]);
        rrcf::PolicyOptions options;
        options.materialize = rrcf::Materialize::never;
        std::vector<double> rates;
        std::vector<rrcf::StateIndex> states(batch);
        std::vector<rrcf::ActionId> actions(batch);
        for (int r = 0; r < repeats; ++r) {
            const auto policy = rrcf::load_policy(spec, file, options);  // the program starts and shakes hands here
            const auto t0 = std::chrono::steady_clock::now();
            for (rrcf::StateIndex first = 0; first < spec.space.size; first += batch) {
                const std::size_t n = std::min<rrcf::StateIndex>(batch, spec.space.size - first);
                for (std::size_t i = 0; i < n; ++i) states[i] = first + i;
                policy->act({states.data(), n}, {actions.data(), n});
            }
            const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            rates.push_back(static_cast<double>(spec.space.size) / s);
        }
        std::sort(rates.begin(), rates.end());
        std::printf("%.0f\n", rates[rates.size() / 2]);
    } catch (const rrcf::Error& e) {
        std::fprintf(stderr, "rrcf_bench_protocol: %s\n", e.one_line().c_str());
        return 2;
    }
    return 0;
}
