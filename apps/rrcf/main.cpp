// The rrcf command line: parses flags, calls the library, prints one-line errors.
#include <unistd.h>

#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>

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

struct ExplainArgs {
    std::string spec, policy, policy_format, state, mode = "exact", format, output;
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
    const rrcf::Spec spec = rrcf::load_spec(a.spec);
    const rrcf::PolicyFile file = rrcf::identify_policy_file(a.policy, a.policy_format);
    const auto policy = rrcf::load_policy(spec, file);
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

    const rrcf::Explanation ex = rrcf::explain(spec.space, *policy, seed, options);
    const std::string report = rrcf::write_report(format, {spec, file, options, ex});
    if (a.output.empty() || a.output == "-") {
        std::cout << report << std::flush;
    } else {
        rrcf::write_output(a.output, report, a.overwrite);
    }
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"rrcf: robustness regions and minimal counterfactuals of one policy decision"};
    app.set_version_flag("--version", std::string("rrcf ") + rrcf::kVersion);
    app.require_subcommand(1);

    ExplainArgs ea;
    CLI::App* explain = app.add_subcommand("explain", "explain one decision: robustness region and minimal counterfactuals");
    explain->add_option("--spec", ea.spec, "state-space spec (YAML)")->required();
    explain->add_option("--policy", ea.policy, "policy file: .csv, .yaml/.yml, .json, .npy")->required();
    explain->add_option("--policy-format", ea.policy_format, "csv|yaml|json|npy (default: from the extension)");
    explain->add_option("--state", ea.state, "seed state: 0,1,2,1 or x=0,y=1,P=Y,D=G")->required();
    explain->add_option("--mode", ea.mode, "exact (default) | cutoff | radius");
    explain->add_option("--max-distance", ea.max_distance, "never leave the ball d(s0,s) <= D (required by radius)")->check(kCount);
    explain->add_option("--max-expanded", ea.max_expanded, "budget: states dequeued and expanded")->check(kCount);
    explain->add_option("--max-policy-queries", ea.max_policy_queries, "budget: distinct states asked")->check(kCount);
    explain->add_option("--max-depth", ea.max_depth, "budget: search hops from the seed")->check(kCount);
    explain->add_option("--format", ea.format, "json | csv | text (default: text on a terminal, else json; or from --output's extension)");
    explain->add_option("--output,-o", ea.output, "write the report to FILE (atomically)");
    explain->add_flag("--overwrite", ea.overwrite, "replace an existing --output file");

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
    } catch (const rrcf::Error& e) {
        std::cerr << "rrcf: error: " << e.one_line() << "\n";
        return kExitError;
    } catch (const std::exception& e) {
        std::cerr << "rrcf: error: rrcf: " << e.what() << " (this is a bug if the input was valid)\n";
        return kExitError;
    }
    return 0;
}
