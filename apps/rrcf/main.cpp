// The rrcf command line: parses flags, calls the library, prints one-line errors.
#include <unistd.h>

#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>

#include "rrcf/check.hpp"
#include "rrcf/error.hpp"
#include "rrcf/output.hpp"
#include "rrcf/policy_file.hpp"
#include "rrcf/report.hpp"
#include "rrcf/search.hpp"
#include "rrcf/spec.hpp"
#include "rrcf/state.hpp"
#include "rrcf/version.hpp"

namespace {

constexpr int kExitError = 2;

// Budgets and distances: plain non-negative integers, said plainly when not.
const CLI::Validator kCount(
    [](std::string& text) -> std::string {
        const bool digits = !text.empty() && text.size() <= 19 &&
                            text.find_first_not_of("0123456789") == std::string::npos;
        return digits ? std::string() : "'" + text + "' is not a non-negative integer";
    },
    "N");

// Flags every command that loads a policy shares.
struct PolicyArgs {
    std::string spec, policy, policy_format;
    std::string onnx_input, onnx_output, encoding, action_from, materialize = "auto";
    std::size_t batch_size = 1024;
    std::uint64_t materialize_threshold = 1'000'000;
};

void add_policy_flags(CLI::App* cmd, PolicyArgs& a) {
    cmd->add_option("--spec", a.spec, "state-space spec (YAML)")->required();
    cmd->add_option("--policy", a.policy, "policy file: .csv, .yaml/.yml, .json, .npy or .onnx")->required();
    cmd->add_option("--policy-format", a.policy_format, "csv|yaml|json|npy|onnx (default: from the extension)");
    cmd->add_option("--onnx-input", a.onnx_input, "network input tensor (default: the first)");
    cmd->add_option("--onnx-output", a.onnx_output, "network output tensor (default: the first)");
    cmd->add_option("--encoding", a.encoding, "one_hot_index|factors|one_hot_factors|template");
    cmd->add_option("--action-from", a.action_from, "argmax (default) | value");
    cmd->add_option("--batch-size", a.batch_size, "states per network call (default 1024)")->check(kCount);
    cmd->add_option("--materialize", a.materialize, "auto (default) | always | never: compute the whole network table first");
    cmd->add_option("--materialize-threshold", a.materialize_threshold, "auto materializes spaces up to N states (default 1000000)")
        ->check(kCount);
}

rrcf::PolicyOptions policy_options(const PolicyArgs& a) {
    rrcf::PolicyOptions o;
    if (!a.onnx_input.empty()) o.observation.input = a.onnx_input;
    if (!a.onnx_output.empty()) o.observation.output = a.onnx_output;
    if (!a.encoding.empty()) {
        o.observation.encoding = rrcf::encoding_named(a.encoding);
        if (!o.observation.encoding)
            throw rrcf::Error("--encoding", "unknown encoding '" + a.encoding + "'", "one_hot_index, factors, one_hot_factors or template");
    }
    if (!a.action_from.empty()) {
        o.observation.action_from = rrcf::action_from_named(a.action_from);
        if (!o.observation.action_from) throw rrcf::Error("--action-from", "unknown value '" + a.action_from + "'", "argmax or value");
    }
    if (a.batch_size == 0) throw rrcf::Error("--batch-size", "must be at least 1");
    o.batch_size = a.batch_size;
    if (a.materialize == "auto") o.materialize = rrcf::Materialize::automatic;
    else if (a.materialize == "always") o.materialize = rrcf::Materialize::always;
    else if (a.materialize == "never") o.materialize = rrcf::Materialize::never;
    else throw rrcf::Error("--materialize", "unknown value '" + a.materialize + "'", "auto, always or never");
    o.materialize_threshold = a.materialize_threshold;
    return o;
}

struct ExplainArgs {
    PolicyArgs policy;
    std::string state, mode = "exact", format, output;
    std::optional<std::uint64_t> max_distance, max_expanded, max_policy_queries, max_depth;
    bool overwrite = false;
};

rrcf::Mode parse_mode(const std::string& m) {
    if (m == "exact") return rrcf::Mode::exact;
    if (m == "cutoff") return rrcf::Mode::cutoff;
    if (m == "radius") return rrcf::Mode::radius;
    throw rrcf::Error("--mode", "unknown mode '" + m + "'", "exact, cutoff or radius");
}

rrcf::ReportFormat parse_format(const ExplainArgs& a) {
    std::string f = a.format;
    if (f.empty() && !a.output.empty()) {
        const std::string ext = std::filesystem::path(a.output).extension().string();
        f = ext == ".csv" ? "csv" : ext == ".txt" ? "text" : "json";
    }
    if (f.empty()) f = ::isatty(STDOUT_FILENO) ? "text" : "json";
    if (f == "json") return rrcf::ReportFormat::json;
    if (f == "csv") return rrcf::ReportFormat::csv;
    if (f == "text") return rrcf::ReportFormat::text;
    throw rrcf::Error("--format", "unknown format '" + f + "'", "json, csv or text");
}

int run_explain(const ExplainArgs& a) {
    const rrcf::Spec spec = rrcf::load_spec(a.policy.spec);
    const rrcf::PolicyFile file = rrcf::identify_policy_file(a.policy.policy, a.policy.policy_format);
    const rrcf::PolicyOptions popt = policy_options(a.policy);
    const rrcf::StateIndex seed = rrcf::parse_state(spec.space, a.state, "--state");

    rrcf::SearchOptions options;
    options.mode = parse_mode(a.mode);
    options.max_distance = a.max_distance;
    options.max_expanded = a.max_expanded;
    options.max_policy_queries = a.max_policy_queries;
    options.max_depth = a.max_depth;
    if (options.mode == rrcf::Mode::radius && !options.max_distance)
        throw rrcf::Error("--mode", "radius mode needs --max-distance", "e.g. --mode radius --max-distance 2");
    for (const auto& [name, value] : {std::pair{"--max-expanded", a.max_expanded},
                                      std::pair{"--max-policy-queries", a.max_policy_queries}})
        if (value && *value == 0) throw rrcf::Error(name, "must be at least 1", "the seed itself needs one");
    const rrcf::ReportFormat format = parse_format(a);

    const auto policy = rrcf::load_policy(spec, file, popt);
    options.batch_size = popt.batch_size;
    const rrcf::Explanation ex = rrcf::explain(spec.space, *policy, seed, options);
    const std::string report = rrcf::write_report(format, {spec, file, options, ex});
    if (a.output.empty() || a.output == "-") {
        std::cout << report << std::flush;
    } else {
        rrcf::write_output(a.output, report, a.overwrite);
    }
    return 0;
}

int run_check(const PolicyArgs& a) {
    const rrcf::Spec spec = rrcf::load_spec(a.spec);
    const rrcf::PolicyFile file = rrcf::identify_policy_file(a.policy, a.policy_format);
    const rrcf::CheckResult result = rrcf::check_policy(spec, file, policy_options(a));
    std::cout << rrcf::check_text(spec, file, result) << std::flush;
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"rrcf: robustness regions and minimal counterfactuals of one policy decision"};
    app.set_version_flag("--version", std::string("rrcf ") + rrcf::kVersion);
    app.require_subcommand(1);

    ExplainArgs ea;
    CLI::App* explain = app.add_subcommand("explain", "explain one decision: robustness region and minimal counterfactuals");
    add_policy_flags(explain, ea.policy);
    explain->add_option("--state", ea.state, "seed state: 0,1,2,1 or x=0,y=1,P=Y,D=G")->required();
    explain->add_option("--mode", ea.mode, "exact (default) | cutoff | radius");
    explain->add_option("--max-distance", ea.max_distance, "never leave the ball d(s0,s) <= D (required by radius)")->check(kCount);
    explain->add_option("--max-expanded", ea.max_expanded, "budget: states dequeued and expanded")->check(kCount);
    explain->add_option("--max-policy-queries", ea.max_policy_queries, "budget: distinct states asked")->check(kCount);
    explain->add_option("--max-depth", ea.max_depth, "budget: search hops from the seed")->check(kCount);
    explain->add_option("--format", ea.format, "json | csv | text (default: text on a terminal, else json; or from --output's extension)");
    explain->add_option("--output,-o", ea.output, "write the report to FILE (atomically)");
    explain->add_flag("--overwrite", ea.overwrite, "replace an existing --output file");

    PolicyArgs ca;
    CLI::App* check = app.add_subcommand("check", "check a spec and a policy together: sizes, tensors, action histogram");
    add_policy_flags(check, ca);

    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        std::string msg = e.what();
        for (char& c : msg)
            if (c == '\n') c = ' ';
        std::cerr << "rrcf: error: command line: " << msg << " (see rrcf --help)\n";
        return kExitError;
    }

    try {
        if (*explain) return run_explain(ea);
        if (*check) return run_check(ca);
    } catch (const rrcf::Error& e) {
        std::cerr << "rrcf: error: " << e.one_line() << "\n";
        return kExitError;
    } catch (const std::exception& e) {
        std::cerr << "rrcf: error: rrcf: " << e.what() << " (this is a bug if the input was valid)\n";
        return kExitError;
    }
    return 0;
}
