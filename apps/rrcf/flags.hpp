#pragma once
// Flags several commands share, and turning their text into library options.
#include <CLI/CLI.hpp>

#include <atomic>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "rrcf/error.hpp"
#include "rrcf/names.hpp"
#include "rrcf/output.hpp"
#include "rrcf/policy_file.hpp"
#include "rrcf/region_output.hpp"
#include "rrcf/render.hpp"
#include "rrcf/search.hpp"
#include "rrcf/spec.hpp"
#include "rrcf/spelling.hpp"

namespace rrcf::cli {

// Set by SIGINT/SIGTERM; searches stop at their next check.
extern std::atomic<bool> g_interrupted;
void catch_signals();

// Test hook: with RRCF_TEST_SIGNAL_AFTER=N (or N:TERM, N:STOP) in the
// environment, the returned policy sends this process SIGINT (SIGTERM, SIGSTOP)
// once it has answered N states, so interruption and lock tests need no sleeps;
// otherwise `policy` itself.
std::unique_ptr<Policy> with_test_signal(std::unique_ptr<Policy> policy);

// Budgets and distances: plain non-negative integers, said plainly when not.
extern const CLI::Validator kCount;
// A file or directory name given to a flag: not empty.
extern const CLI::Validator kFileName;

// A name of E's table, or rrcf::Error(flag, "unknown <noun> 'x'") with a suggestion and the choices.
template <NamedEnum E>
E parse_named(const std::string& text, const char* flag) {
    if (const auto e = from_name<E>(text)) return *e;
    throw Error(flag, std::string("unknown ") + names_of(E{}).noun + " '" + text + "'",
                did_you_mean(text, all_names<E>()) + name_choices<E>());
}

// --spec, --policy and how a network policy is run: explain, batch, check, verify.
struct PolicyFlags {
    std::string spec, policy, policy_format;
    std::string onnx_input, onnx_output, encoding, action_from, materialize = "auto", backend = "auto", agent;
    std::size_t batch_size = 1024;
    std::uint64_t materialize_threshold = 1'000'000;
    std::optional<double> policy_timeout, min_margin;
    void add(CLI::App& cmd, const std::function<CLI::Option*(CLI::Option*)>& require, bool policy_required = true);
    PolicyOptions options() const;
    // --spec, with the no-clear-winner action when --min-margin is given.
    Spec load_spec() const;
};

// The help of --cf-search, for every command that takes it (explain, batch, compare).
extern const char* const kCfSearchHelp;

// The search: explain and batch.
struct SearchFlags {
    std::string mode = "exact", region_output = "auto", max_memory, cf_search = "region", engine = "auto";
    std::vector<std::string> targets;
    std::optional<double> time_limit;
    unsigned jobs = 1;
    std::optional<std::uint64_t> max_distance, max_expanded, max_policy_queries, max_depth;
    void add(CLI::App& cmd, bool mask);  // mask: --region-output offers mask (explain)
    RegionOutput output() const;
    SearchOptions options(const PolicyOptions& policy, const Spec& spec) const;
};

// The format of an --output file: --format when given (an error when the file's
// extension names another format), else its extension's from `extensions`
// (an error naming `what` and the accepted ones when it is another); nullopt
// when there is neither (no --output, "-", or a name without an extension).
template <NamedEnum E>
std::optional<E> output_format(const std::string& format, const std::string& output,
                               std::span<const std::pair<const char*, E>> extensions, const std::string& what) {
    const bool to_file = !output.empty() && output != "-";
    const std::string ext = to_file ? std::filesystem::path(output).extension().string() : "";
    std::optional<E> by_extension;
    std::string accepted;
    for (const auto& [e, f] : extensions) {
        if (ext == e) by_extension = f;
        accepted += (accepted.empty() ? "" : ", ") + std::string(e);
    }
    if (!format.empty()) {
        const E f = parse_named<E>(format, "--format");
        if (by_extension && *by_extension != f)
            throw Error("--format", format + " contradicts the extension of --output " + output,
                        "drop --format, or name the file " + accepted + " to match");
        return f;
    }
    if (by_extension || ext.empty()) return by_extension;
    throw Error("--output", "'" + output + "' has the extension " + ext + ", not " + what,
                "name it " + accepted + ", or give --format " + name_bars<E>());
}

// Throws rrcf::Error naming the later flag when two outputs (flag, path) are one
// file, or a path is empty: the check before any work.
void check_distinct_outputs(const std::vector<std::pair<std::string, std::string>>& outputs);
// The core's refusal of these options (options_refusal), in the flags' words (exit 2).
void check_search_options(const Space& space, const SearchOptions& o);
// --engine fill where the fill cannot answer the options: an error naming why (exit 2).
void check_engine(const Space& space, const SearchOptions& options);
// --engine bounds where the bounds engine cannot answer these options with
// this policy (once loaded): an error naming why (exit 2).
void check_bounds_engine(const Policy& policy, const SearchOptions& options);

// `atlases` atlases of the spec's space, holding `bytes` at once (atlas_memory_bytes,
// streamed_atlas_memory_bytes), where their arrays
// cannot hold it or they need more than 80% of this machine's memory: an error
// naming `flag`, with `hint`, before any work.
void check_atlas_memory(const Spec& spec, std::uint64_t bytes, std::size_t atlases, const char* flag, const char* hint);

// States per policy call when an atlas asks every state: a table answers from
// memory, so large calls; a network or program as --batch-size says.
std::size_t atlas_batch_size(const PolicyFile& file, const PolicyOptions& options);

// A picture file in the format its extension names (else rrcf::Error(flag)),
// staged; commit() puts it in place.
PendingOutput picture_output(const std::string& path, const std::string& flag, const Spec& spec,
                             const std::string& report, const RenderOptions& o, const std::string& source,
                             bool overwrite);

}  // namespace rrcf::cli
