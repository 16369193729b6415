// The rrcf command line: parses flags, calls the library, prints one-line errors.
#include <signal.h>
#include <unistd.h>

#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>

#include "rrcf/batch.hpp"
#include "rrcf/check.hpp"
#include "rrcf/checkpoint.hpp"
#include "rrcf/diff.hpp"
#include "rrcf/error.hpp"
#include "rrcf/output.hpp"
#include "rrcf/policy_file.hpp"
#include "rrcf/render.hpp"
#include "rrcf/report.hpp"
#include "rrcf/report_reader.hpp"
#include "rrcf/search.hpp"
#include "rrcf/seeds.hpp"
#include "rrcf/spec.hpp"
#include "rrcf/state.hpp"
#include "rrcf/version.hpp"

namespace {

constexpr int kExitError = 2;
constexpr int kExitSeedsFailed = 3;
constexpr int kExitInterrupted = 130;

// SIGINT/SIGTERM set this flag; searches stop at their next check and nothing partial is written.
std::atomic<bool> g_interrupted{false};
extern "C" void on_signal(int) { g_interrupted.store(true); }

void catch_signals() {
    struct sigaction sa {};
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    ::sigaction(SIGINT, &sa, nullptr);
    ::sigaction(SIGTERM, &sa, nullptr);
}

// Budgets and distances: plain non-negative integers, said plainly when not.
const CLI::Validator kCount(
    [](std::string& text) -> std::string {
        const bool digits =
            !text.empty() && text.size() <= 19 && text.find_first_not_of("0123456789") == std::string::npos;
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
    cmd->add_option("--materialize", a.materialize,
                    "auto (default) | always | never: compute the whole network table first");
    cmd->add_option("--materialize-threshold", a.materialize_threshold,
                    "auto materializes spaces up to N states (default 1000000)")
        ->check(kCount);
}

rrcf::PolicyOptions policy_options(const PolicyArgs& a) {
    rrcf::PolicyOptions o;
    if (!a.onnx_input.empty()) o.observation.input = a.onnx_input;
    if (!a.onnx_output.empty()) o.observation.output = a.onnx_output;
    if (!a.encoding.empty()) {
        o.observation.encoding = rrcf::from_name<rrcf::Encoding>(a.encoding);
        if (!o.observation.encoding)
            throw rrcf::Error("--encoding", "unknown encoding '" + a.encoding + "'",
                              "one_hot_index, factors, one_hot_factors or template");
    }
    if (!a.action_from.empty()) {
        o.observation.action_from = rrcf::from_name<rrcf::ActionFrom>(a.action_from);
        if (!o.observation.action_from)
            throw rrcf::Error("--action-from", "unknown value '" + a.action_from + "'", "argmax or value");
    }
    if (a.batch_size == 0) throw rrcf::Error("--batch-size", "must be at least 1");
    o.batch_size = a.batch_size;
    if (a.materialize == "auto")
        o.materialize = rrcf::Materialize::automatic;
    else if (a.materialize == "always")
        o.materialize = rrcf::Materialize::always;
    else if (a.materialize == "never")
        o.materialize = rrcf::Materialize::never;
    else
        throw rrcf::Error("--materialize", "unknown value '" + a.materialize + "'", "auto, always or never");
    o.materialize_threshold = a.materialize_threshold;
    return o;
}

// Flags of the search, shared by explain and batch.
struct SearchArgs {
    std::string mode = "exact", region_output = "auto", max_memory, cf_search = "region";
    std::vector<std::string> targets;
    std::optional<double> time_limit;
    unsigned jobs = 1;
    std::optional<std::uint64_t> max_distance, max_expanded, max_policy_queries, max_depth;
};

void add_search_flags(CLI::App* cmd, SearchArgs& a) {
    cmd->add_option("--mode", a.mode, "exact (default) | cutoff | radius");
    cmd->add_option("--max-distance", a.max_distance, "never leave the ball d(s0,s) <= D (required by radius)")
        ->check(kCount);
    cmd->add_option("--max-expanded", a.max_expanded, "budget: states dequeued and expanded")->check(kCount);
    cmd->add_option("--max-policy-queries", a.max_policy_queries, "budget: distinct states asked")->check(kCount);
    cmd->add_option("--max-depth", a.max_depth, "budget: search hops from the seed")->check(kCount);
    cmd->add_option("--time-limit", a.time_limit, "stop the search after SECONDS (reported as stopped: time)")
        ->check(CLI::NonNegativeNumber);
    cmd->add_option("--max-memory", a.max_memory, "bound the search's own memory, e.g. 512M, 4G (default: 80% of RAM)");
    cmd->add_option("--cf-search", a.cf_search,
                    "region (default: the region's boundary, as the thesis) | ball (metric walk through invalid "
                    "states: the metric minimum)");
    cmd->add_option("--target", a.targets,
                    "why not ACTION? the nearest valid states choosing it (label or index; repeatable)")
        ->take_all()
        ->expected(1);
    cmd->add_option("--region-output", a.region_output,
                    "auto (default: list up to 100000 states, else summary) | list | summary | mask (explain only)");
}

// "512M", "4G", "1024K" or bytes.
std::uint64_t memory_size(const std::string& text) {
    std::size_t used = 0;
    double value = 0;
    try {
        value = std::stod(text, &used);
    } catch (const std::exception&) {
        used = 0;
    }
    const std::string unit = text.substr(used);
    const double scale = unit.empty() || unit == "B"   ? 1
                         : unit == "K" || unit == "KB" ? 1024.0
                         : unit == "M" || unit == "MB" ? 1024.0 * 1024
                         : unit == "G" || unit == "GB" ? 1024.0 * 1024 * 1024
                                                       : -1;
    if (used == 0 || scale < 0 || value < 0)
        throw rrcf::Error("--max-memory", "'" + text + "' is not a size", "e.g. 512M or 4G");
    return static_cast<std::uint64_t>(value * scale);
}

std::uint64_t default_max_memory() {
    const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
    return pages > 0 && page > 0
               ? static_cast<std::uint64_t>(0.8 * static_cast<double>(pages) * static_cast<double>(page))
               : std::uint64_t{1} << 34;
}

rrcf::RegionOutput region_output(const SearchArgs& a) {
    if (a.region_output == "auto") return rrcf::RegionOutput::automatic;
    if (a.region_output == "list") return rrcf::RegionOutput::list;
    if (a.region_output == "summary") return rrcf::RegionOutput::summary;
    if (a.region_output == "mask") return rrcf::RegionOutput::mask;
    throw rrcf::Error("--region-output", "unknown value '" + a.region_output + "'", "auto, list, summary or mask");
}

rrcf::SearchOptions search_options(const SearchArgs& a, const rrcf::PolicyOptions& policy, const rrcf::Spec& spec) {
    rrcf::SearchOptions o;
    if (a.cf_search == "region")
        o.cf_search = rrcf::CfSearch::region;
    else if (a.cf_search == "ball")
        o.cf_search = rrcf::CfSearch::ball;
    else
        throw rrcf::Error("--cf-search", "unknown value '" + a.cf_search + "'", "region or ball");
    for (const std::string& t : a.targets) {
        const rrcf::ActionId id = rrcf::action_id(spec, t, "--target");
        if (std::find(o.targets.begin(), o.targets.end(), id) == o.targets.end()) o.targets.push_back(id);
    }
    if (a.mode == "exact")
        o.mode = rrcf::Mode::exact;
    else if (a.mode == "cutoff")
        o.mode = rrcf::Mode::cutoff;
    else if (a.mode == "radius")
        o.mode = rrcf::Mode::radius;
    else
        throw rrcf::Error("--mode", "unknown mode '" + a.mode + "'", "exact, cutoff or radius");
    o.max_distance = a.max_distance;
    o.max_expanded = a.max_expanded;
    o.max_policy_queries = a.max_policy_queries;
    o.max_depth = a.max_depth;
    o.batch_size = policy.batch_size;
    o.jobs = a.jobs;
    o.boundary_limit = rrcf::boundary_limit(region_output(a));
    o.time_limit_s = a.time_limit;
    o.max_memory = a.max_memory.empty() ? default_max_memory() : memory_size(a.max_memory);
    if (o.mode == rrcf::Mode::radius && !o.max_distance)
        throw rrcf::Error("--mode", "radius mode needs --max-distance", "e.g. --mode radius --max-distance 2");
    for (const auto& [name, value] :
         {std::pair{"--max-expanded", a.max_expanded}, std::pair{"--max-policy-queries", a.max_policy_queries}})
        if (value && *value == 0) throw rrcf::Error(name, "must be at least 1", "the seed itself needs one");
    return o;
}

struct ExplainArgs {
    PolicyArgs policy;
    SearchArgs search;
    std::string state, format, output, render, checkpoint, resume_from;
    bool overwrite = false, partial_on_interrupt = false;
};

// A picture file: HTML by its extension, else SVG.
void write_picture(const std::string& path, const rrcf::Spec& spec, const std::string& report,
                   const rrcf::RenderOptions& o, const std::string& source, bool overwrite) {
    const bool html = std::filesystem::path(path).extension() == ".html";
    rrcf::write_output(
        path, html ? rrcf::render_html(spec, report, o, source) : rrcf::render_svg(spec, report, o, source), overwrite);
}

rrcf::ReportFormat report_format(const ExplainArgs& a) {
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
    if (auto why = rrcf::invalid_reason(spec.space, spec.validity, seed))
        throw rrcf::Error("--state", "the seed state " + *why, "give a valid state");
    const auto validity = rrcf::make_state_filter(spec.space, spec.validity);
    rrcf::SearchOptions options = search_options(a.search, popt, spec);
    options.interrupt = &g_interrupted;
    options.validity = validity.get();
    const rrcf::ReportFormat format = report_format(a);

    const rrcf::RegionOutput output = region_output(a.search);
    std::string mask;
    if (output == rrcf::RegionOutput::mask) {
        if (a.output.empty() || a.output == "-")
            throw rrcf::Error("--region-output", "mask needs --output FILE", "the mask is written next to the report");
        mask = std::filesystem::path(a.output).replace_extension(".region.npy").string();
        if (std::filesystem::exists(mask) && !a.overwrite)
            throw rrcf::Error(mask, "already exists", "pass --overwrite to replace it");
    }

    const rrcf::CheckpointKey key = rrcf::checkpoint_key(spec, file, popt, seed, options);
    options.keep_continuation = !a.checkpoint.empty();
    if (!a.checkpoint.empty() && std::filesystem::exists(a.checkpoint) && !a.overwrite)
        throw rrcf::Error(a.checkpoint, "already exists", "pass --overwrite to replace it");
    std::optional<rrcf::Continuation> from;
    if (!a.resume_from.empty()) from = rrcf::read_checkpoint(a.resume_from, key);

    const auto load_started = std::chrono::steady_clock::now();
    const auto policy = rrcf::load_policy(spec, file, popt);
    const double load_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - load_started).count();
    rrcf::Explanation ex;
    if (from) {
        try {
            ex = rrcf::resume(spec.space, *policy, *from, options);
        } catch (const std::invalid_argument& e) {
            throw rrcf::Error(a.resume_from, std::string("checkpoint does not fit this search: ") + e.what(),
                              "write it again with rrcf explain --checkpoint");
        }
        from.reset();
    } else {
        ex = rrcf::explain(spec.space, *policy, seed, options);
    }
    if (!a.checkpoint.empty()) {
        if (ex.continuation) {
            rrcf::write_checkpoint(a.checkpoint, key, *ex.continuation, a.overwrite);
            spdlog::info("stopped ({}); checkpoint {} written: continue with --resume-from {} and larger limits",
                         rrcf::to_string(*ex.stopped), a.checkpoint, a.checkpoint);
            ex.continuation.reset();
        } else {
            spdlog::info("the region search ended without a stop; no checkpoint written");
        }
    }
    const bool interrupted =
        ex.stopped == rrcf::StopReason::interrupted || (ex.walk && ex.walk->stopped == rrcf::StopReason::interrupted);
    if (interrupted && !a.partial_on_interrupt) {
        std::cerr
            << "rrcf: error: explain: interrupted; nothing written (--partial-on-interrupt writes what was reached)\n";
        return kExitInterrupted;
    }
    ex.stats.load_s = load_s;
    ex.stats.materialize_s = policy->counters().materialize_s;
    const std::string report = rrcf::write_report(format, {spec, file, options, ex, output, mask});
    if (!a.render.empty()) {
        const std::string json =
            format == rrcf::ReportFormat::json ? report : rrcf::json_report({spec, file, options, ex, output, mask});
        write_picture(a.render, spec, json, {}, "--render", a.overwrite);
    }
    if (!mask.empty()) rrcf::write_region_mask(mask, spec.space, ex.region, a.overwrite);
    if (a.output.empty() || a.output == "-")
        std::cout << report << std::flush;
    else
        rrcf::write_output(a.output, report, a.overwrite);
    return 0;
}

int run_check(const PolicyArgs& a) {
    const rrcf::Spec spec = rrcf::load_spec(a.spec);
    const rrcf::PolicyFile file = rrcf::identify_policy_file(a.policy, a.policy_format);
    const rrcf::CheckResult result = rrcf::check_policy(spec, file, policy_options(a));
    std::cout << rrcf::check_text(spec, file, result) << std::flush;
    return 0;
}

struct BatchArgs {
    PolicyArgs policy;
    SearchArgs search;
    std::string seeds, out, shard;
    std::optional<std::size_t> shard_count;
    unsigned jobs = 0;
    bool resume = false, quiet = false, render = false;
};

int run_batch(const BatchArgs& a) {
    const rrcf::Spec spec = rrcf::load_spec(a.policy.spec);
    const rrcf::PolicyFile file = rrcf::identify_policy_file(a.policy.policy, a.policy.policy_format);
    const rrcf::PolicyOptions popt = policy_options(a.policy);
    rrcf::BatchOptions o;
    o.search = search_options(a.search, popt, spec);
    o.search.interrupt = &g_interrupted;
    const auto validity = rrcf::make_state_filter(spec.space, spec.validity);
    o.search.validity = validity.get();
    o.region_output = region_output(a.search);
    if (o.region_output == rrcf::RegionOutput::mask)
        throw rrcf::Error("--region-output", "mask is not available in batches", "use summary, list or auto");
    o.search.jobs = 1;  // seeds run in parallel; each search on one thread
    o.render = a.render;
    o.out_dir = a.out;
    o.seeds_source = a.seeds;
    o.jobs = a.jobs;
    o.resume = a.resume;
    o.progress = a.quiet ? rrcf::Progress::quiet : rrcf::Progress::automatic;
    if (a.shard == "auto")
        o.shard = rrcf::shard_from_environment(a.shard_count);
    else if (!a.shard.empty())
        o.shard = rrcf::parse_shard(a.shard);
    if (const char* die = std::getenv("RRCF_TEST_DIE_AFTER")) o.die_after = std::stoul(die);
    const std::vector<rrcf::Seed> seeds = rrcf::read_seeds(spec.space, a.seeds);

    const auto policy = rrcf::load_policy(spec, file, popt);
    const rrcf::BatchResult r = rrcf::run_batch(spec, file, *policy, seeds, o);
    if (r.interrupted) {
        std::cerr << "rrcf: error: " << a.out << ": interrupted after " << r.ok + r.failed << " of " << r.seeds
                  << " seeds (rerun with --resume to finish)\n";
        return kExitInterrupted;
    }
    spdlog::info("{} seeds: {} ok, {} failed{}{}", r.seeds, r.ok, r.failed,
                 r.resumed ? ", " + std::to_string(r.resumed) + " resumed" : "",
                 r.policy_evaluations ? ", " + std::to_string(*r.policy_evaluations) + " network evaluations" : "");
    return r.failed ? kExitSeedsFailed : 0;
}

void setup_logging(const std::string& level, bool verbose, bool quiet) {
    auto logger = spdlog::stderr_logger_mt("rrcf");
    logger->set_pattern("rrcf: %v");
    spdlog::set_default_logger(logger);
    spdlog::level::level_enum l = spdlog::level::from_str(level);
    if (verbose) l = spdlog::level::debug;
    if (quiet) l = spdlog::level::warn;
    spdlog::set_level(l);
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"rrcf: robustness regions and minimal counterfactuals of one policy decision"};
    app.set_version_flag("--version", std::string("rrcf ") + rrcf::kVersion);
    app.require_subcommand(1);
    std::string log_level = "info";
    bool verbose = false;
    app.add_option("--log-level", log_level, "trace|debug|info|warn|error|off (default info)")
        ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}));
    app.add_flag("-v,--verbose", verbose, "log debug messages");

    ExplainArgs ea;
    CLI::App* explain =
        app.add_subcommand("explain", "explain one decision: robustness region and minimal counterfactuals");
    add_policy_flags(explain, ea.policy);
    explain->add_option("--state", ea.state, "seed state: 0,1,2,1 or x=0,y=1,P=Y,D=G")->required();
    add_search_flags(explain, ea.search);
    explain->add_option("--format", ea.format,
                        "json | csv | text (default: text on a terminal, else json; or from --output's extension)");
    explain->add_option("--output,-o", ea.output, "write the report to FILE (atomically)");
    explain->add_flag("--overwrite", ea.overwrite, "replace an existing --output file");
    explain->add_option("--jobs,-j", ea.search.jobs, "threads expanding the search (default 1)")->check(kCount);
    explain->add_option("--render", ea.render, "also draw the explanation: out.svg or out.html");
    explain->add_option("--checkpoint", ea.checkpoint,
                        "on a budget, time, memory or interrupt stop, save the search to FILE for --resume-from");
    explain->add_option("--resume-from", ea.resume_from,
                        "go on from a checkpoint written by --checkpoint (same spec, policy, state, mode, bounds)");
    explain->add_flag("--partial-on-interrupt", ea.partial_on_interrupt,
                      "on SIGINT/SIGTERM write the report reached so far (stopped: interrupted)");

    PolicyArgs ca;
    CLI::App* check =
        app.add_subcommand("check", "check a spec and a policy together: sizes, tensors, action histogram");
    add_policy_flags(check, ca);

    BatchArgs ba;
    CLI::App* batch = app.add_subcommand("batch", "explain every seed of a list: parallel, resumable, shardable");
    add_policy_flags(batch, ba.policy);
    batch
        ->add_option("--seeds", ba.seeds,
                     "seed list: CSV with factor-name header, JSON Lines, or --state lines; - for stdin")
        ->required();
    batch->add_option("--out", ba.out, "output directory")->required();
    add_search_flags(batch, ba.search);
    batch->add_option("--jobs,-j", ba.jobs, "threads (default: all cores)")->check(kCount);
    batch->add_flag("--resume", ba.resume, "continue a batch in --out: skip seeds already done");
    batch->add_option("--shard", ba.shard, "K/N: the seeds whose position % N == K; auto: from Slurm or Kubernetes");
    batch->add_option("--shard-count", ba.shard_count, "N for --shard auto with JOB_COMPLETION_INDEX")->check(kCount);
    batch->add_flag("--quiet,-q", ba.quiet, "no progress, warnings only");
    batch->add_flag("--render", ba.render, "also draw each explanation: DIR/reports/<id>.svg");

    struct RenderArgs {
        std::string report, spec, output, show = "both", policy, policy_format;
        bool overwrite = false;
    } ra;
    CLI::App* render = app.add_subcommand("render", "draw a report as SVG or HTML panels of the grid");
    render->add_option("report", ra.report, "a report written by rrcf explain or rrcf batch")->required();
    render->add_option("--spec", ra.spec, "the spec, for its render: block (default: the report's own factors)");
    render->add_option("--output,-o", ra.output, "out.svg or out.html (default: SVG on standard output)");
    render->add_option("--show", ra.show, "region | counterfactuals | both (default)");
    render->add_option("--policy", ra.policy, "draw this policy's action in every cell, lightly, underneath");
    render->add_option("--policy-format", ra.policy_format, "csv|yaml|json|npy|onnx (default: from the extension)");
    render->add_flag("--overwrite", ra.overwrite, "replace an existing --output file");

    std::vector<std::string> merge_dirs;
    std::string merge_out;
    CLI::App* merge = app.add_subcommand("merge", "join shard outputs into one batch directory");
    merge->add_option("dirs", merge_dirs, "shard output directories")->required();
    merge->add_option("--out", merge_out, "merged batch directory")->required();

    std::string diff_a, diff_b;
    CLI::App* diff =
        app.add_subcommand("diff", "compare two reports or batch directories by explanation (exit 1 when they differ)");
    diff->add_option("a", diff_a, "report or batch directory")->required();
    diff->add_option("b", diff_b, "report or batch directory")->required();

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
        setup_logging(log_level, verbose, *batch && ba.quiet);
        catch_signals();
        if (*explain) return run_explain(ea);
        if (*check) return run_check(ca);
        if (*batch) return run_batch(ba);
        if (*render) {
            const std::string report = rrcf::read_text_file(ra.report, "give a report written by rrcf explain");
            const rrcf::Spec spec =
                ra.spec.empty() ? rrcf::spec_from_report(report, ra.report) : rrcf::load_spec(ra.spec);
            rrcf::RenderOptions o;
            if (ra.show == "region")
                o.show = rrcf::RenderShow::region;
            else if (ra.show == "counterfactuals")
                o.show = rrcf::RenderShow::counterfactuals;
            else if (ra.show != "both")
                throw rrcf::Error("--show", "unknown view '" + ra.show + "'", "region, counterfactuals or both");
            if (!ra.policy.empty())
                o.policy = rrcf::all_actions(spec, rrcf::identify_policy_file(ra.policy, ra.policy_format));
            if (ra.output.empty() || ra.output == "-")
                std::cout << rrcf::render_svg(spec, report, o, ra.report) << std::flush;
            else
                write_picture(ra.output, spec, report, o, ra.report, ra.overwrite);
            return 0;
        }
        if (*merge) {
            rrcf::merge_batches(merge_dirs, merge_out);
            return 0;
        }
        if (*diff) {
            const rrcf::DiffResult r = rrcf::diff_explanations(diff_a, diff_b);
            std::cout << r.text << std::flush;
            return r.equal ? 0 : 1;
        }
    } catch (const rrcf::Error& e) {
        std::cerr << "rrcf: error: " << e.one_line() << "\n";
        return kExitError;
    } catch (const std::exception& e) {
        std::cerr << "rrcf: error: rrcf: " << e.what() << " (this is a bug if the input was valid)\n";
        return kExitError;
    }
    return 0;
}
