#pragma once
// Shared test fixtures: policies from functions, temporary files, small spaces.
#include <atomic>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "rrcf/policy.hpp"
#include "rrcf/space.hpp"
#include "rrcf/spec.hpp"
#include "rrcf/state_set.hpp"

namespace rrcf::test {

class FunctionPolicy final : public Policy {
public:
    explicit FunctionPolicy(std::function<ActionId(StateIndex)> f) : f_(std::move(f)) {}
    void act(std::span<const StateIndex> states, std::span<ActionId> actions) override {
        for (std::size_t i = 0; i < states.size(); ++i) actions[i] = f_(states[i]);
        calls += states.size();
    }
    std::atomic<std::uint64_t> calls = 0;  // concurrent searches (jobs > 1) call act() from many threads
    // What answers_concurrently() says: true, so that searches with jobs > 1
    // open layers in parallel (f_ must then be thread-safe, as the tests' are).
    bool concurrent = true;
    bool answers_concurrently() const override { return concurrent; }

private:
    std::function<ActionId(StateIndex)> f_;
};

// Every directory temp_dir() made, removed when the test process ends.
struct TempDirs {
    std::vector<std::filesystem::path> made;
    ~TempDirs() {
        for (const auto& d : made) {
            std::error_code ec;
            std::filesystem::remove_all(d, ec);
        }
    }
};

inline std::string temp_dir() {
    static TempDirs dirs;
    static int counter = 0;
    auto dir = std::filesystem::temp_directory_path() /
               ("rrcf-test-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
    std::filesystem::create_directories(dir);
    dirs.made.push_back(dir);
    return dir.string();
}

inline std::string write_temp(const std::string& name, const std::string& content) {
    const std::string path = temp_dir() + "/" + name;
    std::ofstream(path, std::ios::binary) << content;
    return path;
}

inline Factor numeric(const std::string& name, std::int64_t lo, std::int64_t hi, std::uint64_t weight = 1) {
    Factor f;
    f.name = name;
    f.kind = FactorKind::numeric;
    f.lo = lo;
    f.size = static_cast<std::uint64_t>(hi - lo + 1);
    f.weight = weight;
    return f;
}

inline Factor categorical(const std::string& name, std::vector<std::string> labels, std::uint64_t weight = 1) {
    Factor f;
    f.name = name;
    f.kind = FactorKind::categorical;
    f.size = labels.size();
    f.labels = std::move(labels);
    f.weight = weight;
    return f;
}

inline Factor cyclic(const std::string& name, std::uint64_t n, std::uint64_t weight = 1) {
    Factor f;
    f.name = name;
    f.kind = FactorKind::cyclic;
    f.size = n;
    f.weight = weight;
    return f;
}

// The states of a set, a list, or a list of counterfactuals (anything with .state), as a set.
inline std::set<StateIndex> states_of(const StateSet& set) {
    const auto v = set.to_vector();
    return {v.begin(), v.end()};
}
inline std::set<StateIndex> states_of(const std::vector<StateIndex>& v) { return {v.begin(), v.end()}; }
template <class C>
requires requires(const C& c) { c.state; }
std::set<StateIndex> states_of(const std::vector<C>& list) {
    std::set<StateIndex> s;
    for (const C& c : list) s.insert(c.state);
    return s;
}

inline Spec taxi_spec() { return load_spec(std::string(RRCF_SOURCE_DIR) + "/configs/taxi-v3.yaml"); }

}  // namespace rrcf::test
