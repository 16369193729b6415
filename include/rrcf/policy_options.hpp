#pragma once
// How network policies are run (batching, materializing, the observation given
// by flags); tables ignore these.
#include <atomic>
#include <cstddef>
#include <functional>
#include <optional>
#include <string>

#include "rrcf/names.hpp"
#include "rrcf/observation.hpp"
#include "rrcf/space.hpp"

namespace rrcf {

enum class Materialize { automatic, always, never };
inline constexpr Named<Materialize> kMaterializeNames[] = {
    {Materialize::automatic, "auto"}, {Materialize::always, "always"}, {Materialize::never, "never"}};
constexpr NameTable<Materialize> names_of(Materialize) { return {"value", kMaterializeNames}; }

// Which runtime evaluates an ONNX network: auto takes the native evaluator
// where the graph is dense (every node a dense layer) and OpenCV DNN otherwise.
enum class Backend { automatic, opencv, native };
inline constexpr Named<Backend> kBackendNames[] = {
    {Backend::automatic, "auto"}, {Backend::opencv, "opencv"}, {Backend::native, "native"}};
constexpr NameTable<Backend> names_of(Backend) { return {"backend", kBackendNames}; }

// How network policies are run; tables ignore these.
struct PolicyOptions {
    ObservationConfig observation;  // flags: override the spec and the side-car
    std::size_t batch_size = 1024;  // states per network call
    Materialize materialize = Materialize::automatic;
    Backend backend = Backend::automatic;          // networks: the runtime (reported as the setting "backend")
    StateIndex materialize_threshold = 1'000'000;  // automatic: whole table when |S| <= this
    unsigned jobs = 1;                             // materializing: network calls at once (the command's --jobs)
    std::string agent;                             // Markov games: whose decision (a name or index of spec.agents)
    std::optional<double> policy_timeout_s;        // programs: seconds to answer one call (default 60)
    std::optional<double> min_margin;              // networks: only clear winners (clear_winner.hpp); the spec
                                                   // then ends with the no-clear-winner action
    const std::atomic<bool>* interrupt = nullptr;  // programs: stop waiting when it becomes true
    // Materializing: told the states done of the total after each batch (the loading thread).
    std::function<void(std::uint64_t done, std::uint64_t total)> progress;
};

// Whether a network's whole table is computed up front for a space of `states`.
// `auto` never materializes a program (format "exec"): a program may be slow,
// and only the states the search needs (within its budgets) are asked.
inline bool materializes(StateIndex states, const PolicyOptions& options, const std::string& format = "onnx") {
    return options.materialize == Materialize::always || (options.materialize == Materialize::automatic &&
                                                          format != "exec" && states <= options.materialize_threshold);
}

// The side-car of a network: PATH + ".yaml", read when it exists.
inline std::string sidecar_path(const std::string& policy_path) { return policy_path + ".yaml"; }

}  // namespace rrcf
