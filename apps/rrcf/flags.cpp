#include "flags.hpp"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "rrcf/atlas.hpp"
#include "rrcf/clear_winner.hpp"
#include "rrcf/output.hpp"

namespace rrcf::cli {

std::atomic<bool> g_interrupted{false};

namespace {

extern "C" void on_signal(int) { g_interrupted.store(true); }

// "512M", "4G", "1.5G", "1024K" or bytes: digits, an optional fraction, a unit.
// No sign, exponent, nan or inf; a size past 2^64 bytes is refused, not wrapped.
std::uint64_t memory_size(const std::string& text) {
    const Error bad("--max-memory", "'" + text + "' is not a size", "e.g. 512M or 4G");
    std::size_t digits = 0;
    while (digits < text.size() && (std::isdigit(static_cast<unsigned char>(text[digits])) || text[digits] == '.'))
        ++digits;
    const std::string number = text.substr(0, digits), unit = text.substr(digits);
    if (number.empty() || number.front() == '.' || number.back() == '.' ||
        std::count(number.begin(), number.end(), '.') > 1)
        throw bad;
    const int shift = unit.empty() || unit == "B"   ? 0
                      : unit == "K" || unit == "KB" ? 10
                      : unit == "M" || unit == "MB" ? 20
                      : unit == "G" || unit == "GB" ? 30
                      : unit == "T" || unit == "TB" ? 40
                                                    : -1;
    if (shift < 0) throw bad;
    const Error too_large("--max-memory", "'" + text + "' is 2^64 bytes or more", "e.g. 512M or 4G");
    if (number.find('.') != std::string::npos) {  // a fraction of a unit: exact enough in a double
        const double bytes = std::strtod(number.c_str(), nullptr) * std::ldexp(1.0, shift);
        if (!(bytes < 18446744073709551616.0)) throw too_large;
        return static_cast<std::uint64_t>(bytes);
    }
    std::uint64_t value = 0;
    const auto [end, ec] = std::from_chars(number.data(), number.data() + number.size(), value);
    if (ec != std::errc() || end != number.data() + number.size() || (shift && value >> (64 - shift))) throw too_large;
    return value << shift;
}

std::uint64_t default_max_memory() {
    const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
    return pages > 0 && page > 0
               ? static_cast<std::uint64_t>(0.8 * static_cast<double>(pages) * static_cast<double>(page))
               : std::uint64_t{1} << 34;
}

class SignalAfter final : public ForwardingPolicy {
public:
    SignalAfter(std::unique_ptr<Policy> inner, std::uint64_t after, int signal)
        : ForwardingPolicy(std::move(inner)), after_(after), signal_(signal) {}
    void act(std::span<const StateIndex> states, std::span<ActionId> actions) override {
        inner().act(states, actions);
        if (answered_.fetch_add(states.size()) + states.size() >= after_ && !sent_.exchange(true))
            ::kill(::getpid(), signal_);
    }
    bool action_word(std::uint64_t, ActionId, std::uint64_t&) override { return false; }  // every answer counted

private:
    const std::uint64_t after_;
    const int signal_;
    std::atomic<std::uint64_t> answered_{0};
    std::atomic<bool> sent_{false};
};

}  // namespace

std::unique_ptr<Policy> with_test_signal(std::unique_ptr<Policy> policy) {
    const char* hook = std::getenv("RRCF_TEST_SIGNAL_AFTER");
    if (!hook) return policy;
    const std::string text = hook;
    const int signal = text.ends_with(":TERM") ? SIGTERM : text.ends_with(":STOP") ? SIGSTOP : SIGINT;
    return std::make_unique<SignalAfter>(std::move(policy), std::stoull(text), signal);
}

void catch_signals() {
    struct sigaction sa {};
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    ::sigaction(SIGINT, &sa, nullptr);
    ::sigaction(SIGTERM, &sa, nullptr);
}

const CLI::Validator kCount(
    [](std::string& text) -> std::string {
        const bool digits =
            !text.empty() && text.size() <= 19 && text.find_first_not_of("0123456789") == std::string::npos;
        return digits ? std::string() : "'" + text + "' is not a non-negative integer";
    },
    "N");

const CLI::Validator kFileName(
    [](std::string& text) { return text.empty() ? std::string("an empty file name") : std::string(); }, "FILE");

void PolicyFlags::add(CLI::App& cmd, const std::function<CLI::Option*(CLI::Option*)>& require, bool policy_required) {
    require(cmd.add_option("--spec", spec, "state-space spec (YAML)"));
    CLI::Option* p =
        cmd.add_option("--policy", policy, "policy file: " + policy_format_extensions() + ", or exec:COMMAND");
    if (policy_required) require(p);
    cmd.add_option("--agent", agent, "Markov games: whose decision, a name or index of the spec's agents");
    cmd.add_option("--policy-timeout", policy_timeout, "programs: seconds to answer one call (default 60)")
        ->check(CLI::PositiveNumber);
    cmd.add_option("--min-margin", min_margin,
                   "networks: a state takes an action only when it wins by at least M (else no-clear-winner)");
    cmd.add_option("--policy-format", policy_format, policy_format_names() + " (default: from the extension)");
    cmd.add_option("--onnx-input", onnx_input, "network input tensor (default: the first)");
    cmd.add_option("--onnx-output", onnx_output, "network output tensor (default: the first)");
    cmd.add_option("--encoding", encoding, name_bars<Encoding>());
    cmd.add_option("--action-from", action_from, name_bars<ActionFrom>() + " (default argmax)");
    cmd.add_option("--batch-size", batch_size, "states per network call (default 1024)")->check(kCount);
    cmd.add_option("--backend", backend,
                   name_bars<Backend>() + " (default auto: native for dense networks, else opencv); docs/policies.md#backends");
    cmd.add_option("--materialize", materialize,
                   name_bars<Materialize>() + " (default auto): compute the whole network table first");
    cmd.add_option("--materialize-threshold", materialize_threshold,
                   "auto materializes spaces up to N states (default 1000000)")
        ->check(kCount);
}

PolicyOptions PolicyFlags::options() const {
    PolicyOptions o;
    if (!onnx_input.empty()) o.observation.input = onnx_input;
    if (!onnx_output.empty()) o.observation.output = onnx_output;
    if (!encoding.empty()) o.observation.encoding = parse_named<Encoding>(encoding, "--encoding");
    if (!action_from.empty()) o.observation.action_from = parse_named<ActionFrom>(action_from, "--action-from");
    if (batch_size == 0) throw Error("--batch-size", "must be at least 1");
    o.batch_size = batch_size;
    o.materialize = parse_named<Materialize>(materialize, "--materialize");
    o.materialize_threshold = materialize_threshold;
    o.backend = parse_named<Backend>(backend, "--backend");
    o.agent = agent;
    if (policy_timeout && !(std::isfinite(*policy_timeout) && *policy_timeout <= 1e6))
        throw Error("--policy-timeout", "must be a finite number of seconds, at most 1000000",
                    "e.g. --policy-timeout 120");
    o.policy_timeout_s = policy_timeout;
    if (min_margin && !(std::isfinite(*min_margin) && *min_margin >= 0))
        throw Error("--min-margin", "must be a finite number, at least 0", "e.g. --min-margin 0.5");
    o.min_margin = min_margin;
    o.interrupt = &g_interrupted;
    return o;
}

Spec PolicyFlags::load_spec() const {
    Spec s = rrcf::load_spec(spec);
    return min_margin ? with_no_clear_winner(std::move(s), spec) : s;
}

const char* const kCfSearchHelp =
    "region (default: the region's boundary, as the thesis) | ball (metric walk through invalid states: the metric "
    "minimum)";

void SearchFlags::add(CLI::App& cmd, bool mask) {
    cmd.add_option("--mode", mode, name_bars<Mode>() + " (default exact)");
    cmd.add_option("--max-distance", max_distance, "never leave the ball d(s0,s) <= D (required by radius)")
        ->check(kCount);
    cmd.add_option("--max-expanded", max_expanded, "budget: states dequeued and expanded")->check(kCount);
    cmd.add_option("--max-policy-queries", max_policy_queries, "budget: distinct states asked")->check(kCount);
    cmd.add_option("--max-depth", max_depth, "budget: search hops from the seed")->check(kCount);
    cmd.add_option("--time-limit", time_limit, "stop the search after SECONDS (reported as stopped: time)")
        ->check(CLI::NonNegativeNumber);
    cmd.add_option("--max-memory", max_memory, "bound the search's own memory, e.g. 512M, 4G (default: 80% of RAM)");
    cmd.add_option(
        "--engine", engine,
        "how exact mode finds the region: auto (default: fill or bounds where they apply, see "
        "docs/usage.md#search-engines) | queue (in metric order) | fill (a bitset flood fill) | bounds (boxes a "
        "dense network is proved to answer alike)");
    cmd.add_option("--cf-search", cf_search, kCfSearchHelp);
    cmd.add_option("--target", targets,
                   "why not ACTION? the nearest valid states choosing it (label or index; repeatable)")
        ->take_all()
        ->expected(1);
    cmd.add_option(
        "--region-output", region_output,
        std::string("auto (default: list up to 100000 states, else summary) | list | summary (sizes, and "
                    "the first 100 of each counterfactual list)") +
            (mask ? " | mask (summary, with the region and the minimal counterfactuals in .npy files)" : ""));
}

RegionOutput SearchFlags::output() const { return parse_named<RegionOutput>(region_output, "--region-output"); }

SearchOptions SearchFlags::options(const PolicyOptions& policy, const Spec& spec) const {
    SearchOptions o;
    o.cf_search = parse_named<CfSearch>(cf_search, "--cf-search");
    o.engine = parse_named<Engine>(engine, "--engine");
    for (const std::string& t : targets) {
        const ActionId id = action_id(spec, t, "--target");
        if (std::find(o.targets.begin(), o.targets.end(), id) == o.targets.end()) o.targets.push_back(id);
    }
    o.mode = parse_named<Mode>(mode, "--mode");
    o.max_distance = max_distance;
    o.max_expanded = max_expanded;
    o.max_policy_queries = max_policy_queries;
    o.max_depth = max_depth;
    o.batch_size = policy.batch_size;
    o.jobs = jobs;
    o.boundary_limit = boundary_limit(output());
    if (time_limit && !std::isfinite(*time_limit))
        throw Error("--time-limit", "must be a finite number of seconds", "e.g. --time-limit 60");
    o.time_limit_s = time_limit;
    o.max_memory = max_memory.empty() ? default_max_memory() : memory_size(max_memory);
    check_search_options(spec.space, o);
    check_engine(spec.space, o);
    return o;
}

namespace {

// The core's refusals of search options (options_refusal) as the command line
// says them: the flag, its words and a hint, by the option the core names.
struct RefusalText {
    const char* option;
    const char* flag;
    std::string (*message)(const Space& space);
    const char* hint;
};
const RefusalText kRefusalTexts[] = {
    {"mode", "--mode", [](const Space&) { return std::string("radius mode needs --max-distance"); },
     "e.g. --mode radius --max-distance 2"},
    {"max_expanded", "--max-expanded", [](const Space&) { return std::string("must be at least 1"); },
     "the seed itself needs one"},
    {"max_policy_queries", "--max-policy-queries", [](const Space&) { return std::string("must be at least 1"); },
     "the seed itself needs one"},
    {"max_depth", "--max-depth",
     [](const Space& space) {
         return "works on spaces of at most 2^40 states; this one has " + std::to_string(space.size);
     },
     "bound the search with --max-distance or --max-expanded instead"},
};

}  // namespace

void check_search_options(const Space& space, const SearchOptions& o) {
    const auto refusal = options_refusal(space, o);
    if (!refusal) return;
    for (const RefusalText& t : kRefusalTexts)
        if (refusal->option == t.option) throw Error(t.flag, t.message(space), t.hint);
    throw Error("search options", refusal->why);  // an option the table lacks: the core's own words
}

void check_engine(const Space& space, const SearchOptions& o) {
    if (o.engine != Engine::fill) return;
    if (const auto why = fill_refusal(space, o))
        throw Error("--engine", "fill cannot answer with " + *why,
                    "--engine auto takes the queue for it; see docs/usage.md#search-engines");
}

void check_bounds_engine(const Policy& policy, const SearchOptions& o) {
    if (o.engine != Engine::bounds) return;
    if (const auto why = bounds_refusal(policy, o))
        throw Error("--engine", "bounds cannot answer with " + *why,
                    "--engine auto takes another engine for it; see docs/usage.md#search-engines");
}

void check_distinct_outputs(const std::vector<std::pair<std::string, std::string>>& outputs) {
    std::vector<std::pair<std::string, std::filesystem::path>> seen;
    for (const auto& [flag, path] : outputs) {
        std::error_code ec;
        const std::filesystem::path p = std::filesystem::weakly_canonical(std::filesystem::absolute(path, ec), ec);
        for (const auto& [other, q] : seen)
            if (p == q)
                throw Error(flag, "'" + path + "' is also the " + other + " file",
                            "give each output a file of its own");
        seen.emplace_back(flag, p);
    }
}

PendingOutput picture_output(const std::string& path, const std::string& flag, const Spec& spec,
                             const std::string& report, const RenderOptions& o, const std::string& source,
                             bool overwrite) {
    return PendingOutput(path, overwrite, render_picture(picture_format_of(path, flag), spec, report, o, source));
}

std::size_t atlas_batch_size(const PolicyFile& file, const PolicyOptions& options) {
    return is_computed(file) ? std::max<std::size_t>(options.batch_size, 1) : std::size_t{1} << 16;
}

void check_atlas_memory(const Spec& spec, std::uint64_t bytes, std::size_t atlases, const char* flag,
                        const char* hint) {
    const Space& space = spec.space;
    if (space.size > kMaxAtlasStates)
        throw Error(flag,
                    "the space has " + std::to_string(space.size) + " states; an atlas holds at most " +
                        std::to_string(kMaxAtlasStates),
                    hint);
    const double physical =
        static_cast<double>(::sysconf(_SC_PHYS_PAGES)) * static_cast<double>(::sysconf(_SC_PAGESIZE));
    const auto needed = static_cast<double>(bytes);
    if (physical > 0 && needed > 0.8 * physical)
        throw Error(flag,
                    (atlases > 1 ? std::to_string(atlases) + " atlases of " : "an atlas of ") +
                        std::to_string(space.size) + " states need" + (atlases > 1 ? " " : "s ") +
                        std::to_string(static_cast<std::uint64_t>(needed / (1 << 20))) +
                        " MiB, more than 80% of this machine's " +
                        std::to_string(static_cast<std::uint64_t>(physical / (1 << 20))) + " MiB",
                    std::string("run it on a machine with more memory, or ") + hint);
}

}  // namespace rrcf::cli
