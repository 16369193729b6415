// The Python module rrcf._rrcf: the same library calls as the CLI's explain
// and verify (and its flags' checks, apps/rrcf/flags.cpp), with a Python
// callable as one more kind of policy. Reports go back as the CLI's JSON text.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <Python.h>

#include <algorithm>
#include <atomic>
#include <climits>
#include <csignal>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

#include "../../apps/rrcf/flags.hpp"
#include "rrcf/atlas.hpp"
#include "rrcf/atlas_files.hpp"
#include "rrcf/cached_policy.hpp"
#include "rrcf/clear_winner.hpp"
#include "rrcf/comparison.hpp"
#include "rrcf/decision_margin.hpp"
#include "rrcf/report.hpp"
#include "rrcf/report_reader.hpp"
#include "rrcf/spelling.hpp"
#include "rrcf/state.hpp"
#include "rrcf/validity.hpp"
#include "rrcf/verify.hpp"
#include "rrcf/version.hpp"

namespace nb = nanobind;
using namespace rrcf;

namespace {

// Ctrl-C while the core runs without the GIL: Python's handler cannot run
// then, so for the call's length SIGINT sets this flag instead (the core's
// and the programs' interrupt), and the call ends in KeyboardInterrupt.
std::atomic<bool> g_sigint{false};

extern "C" void on_sigint(int) { g_sigint.store(true); }

// Installed only by a call from Python's main thread (where signals arrive),
// the handler before restored as it was; elsewhere no flag (nullptr).
class InterruptScope {
public:
    InterruptScope() {
        const nb::object threading = nb::module_::import_("threading");
        main_ = threading.attr("current_thread")().is(threading.attr("main_thread")());
        if (!main_) return;
        g_sigint.store(false);
        struct sigaction on {};
        on.sa_handler = on_sigint;
        sigemptyset(&on.sa_mask);
        sigaction(SIGINT, &on, &before_);
    }
    ~InterruptScope() {
        if (!main_) return;
        sigaction(SIGINT, &before_, nullptr);
        g_sigint.store(false);
    }
    InterruptScope(const InterruptScope&) = delete;
    InterruptScope& operator=(const InterruptScope&) = delete;

    const std::atomic<bool>* flag() const { return main_ ? &g_sigint : nullptr; }
    // With the GIL: KeyboardInterrupt where Ctrl-C came during the call.
    void raise_if_interrupted() const {
        if (!main_ || !g_sigint.load()) return;
        PyErr_SetNone(PyExc_KeyboardInterrupt);
        throw nb::python_error();
    }

private:
    bool main_ = false;
    struct sigaction before_ {};
};

// A Python callable f(positions) -> actions: positions an (n, factors) int64
// array, actions n action indices or labels. Called with the GIL, a batch at a
// time, from the thread that called rrcf (answers_concurrently is false).
class CallablePolicy final : public Policy {
public:
    // Made with the GIL held; settings() is asked without it, so the repr is taken here.
    CallablePolicy(nb::object f, const Spec& spec, std::size_t batch)
        : f_(std::move(f)), repr_(nb::cast<std::string>(nb::repr(f_))), spec_(spec), batch_(batch) {}

    void act(std::span<const StateIndex> states, std::span<ActionId> actions) override {
        nb::gil_scoped_acquire gil;
        for (std::size_t first = 0; first < states.size(); first += batch_) {
            const std::size_t n = std::min(batch_, states.size() - first);
            ask(states.subspan(first, n), actions.subspan(first, n));
        }
    }

    std::vector<PolicySetting> settings() const override { return {{"callable", repr_, SettingSource::program}}; }

    // The exception the callable raised (or KeyboardInterrupt), to raise again in Python.
    std::optional<nb::python_error> raised;

private:
    void ask(std::span<const StateIndex> states, std::span<ActionId> actions) {
        const std::size_t k = spec_.space.factors.size();
        auto* data = new std::int64_t[states.size() * k];
        nb::capsule owner(data, [](void* p) noexcept { delete[] static_cast<std::int64_t*>(p); });
        for (std::size_t i = 0; i < states.size(); ++i)
            for (std::size_t j = 0; j < k; ++j)
                data[i * k + j] = static_cast<std::int64_t>(position(spec_.space, states[i], j));
        const std::size_t shape[2] = {states.size(), k};
        nb::ndarray<nb::numpy, std::int64_t> array(data, 2, shape, owner);
        try {
            if (g_sigint.load()) PyErr_SetNone(PyExc_KeyboardInterrupt);
            if (PyErr_Occurred() || PyErr_CheckSignals() != 0) throw nb::python_error();
            const nb::object answer = f_(array);
            if (nb::len(answer) != actions.size())
                throw Error("policy",
                            "the callable answered " + std::to_string(nb::len(answer)) + " actions for " +
                                std::to_string(actions.size()) + " states",
                            "return one action per row of its argument");
            if (read_integers<std::int64_t, std::int32_t, std::uint8_t, std::int8_t, std::uint16_t, std::int16_t,
                              std::uint32_t, std::uint64_t>(answer, states, actions))
                return;
            std::size_t i = 0;  // a list, or labels: one element at a time
            for (nb::handle a : answer) {
                actions[i] = action_of(a, states[i]);
                ++i;
            }
        } catch (nb::python_error& e) {
            raised.emplace(e);
            throw PolicyFailure("policy", "the callable raised " + std::string(e.what()).substr(0, 200));
        }
    }

    // A 1-D NumPy array of one of the integer types Ts, read without a Python
    // object per element (a vectorized lookup's answer); false for anything else.
    template <class... Ts>
    bool read_integers(nb::handle answer, std::span<const StateIndex> states, std::span<ActionId> actions) const {
        return (read_array<Ts>(answer, states, actions) || ...);
    }
    template <class T>
    bool read_array(nb::handle answer, std::span<const StateIndex> states, std::span<ActionId> actions) const {
        nb::ndarray<const T, nb::ndim<1>, nb::device::cpu> array;
        if (!nb::try_cast(answer, array, false)) return false;
        for (std::size_t i = 0; i < actions.size(); ++i) {
            const T a = array(i);
            const long long id = std::is_signed_v<T> ? static_cast<long long>(a)
                                                     : static_cast<long long>(std::min<std::uint64_t>(a, INT64_MAX));
            actions[i] = checked(id, states[i]);
        }
        return true;
    }

    ActionId action_of(nb::handle a, StateIndex s) const {
        if (nb::isinstance<nb::str>(a)) return action_id(spec_, nb::cast<std::string>(a), "policy");
        return checked(nb::cast<long long>(nb::int_(a)), s);
    }

    ActionId checked(long long id, StateIndex s) const {
        if (id < 0 || static_cast<std::size_t>(id) >= spec_.actions.size())
            throw Error("policy",
                        "the callable answered action " + std::to_string(id) + " for " + state_text(spec_.space, s),
                        "an action index from 0 to " + std::to_string(spec_.actions.size() - 1) + ", or a label");
        return static_cast<ActionId>(id);
    }

    nb::object f_;
    std::string repr_;
    const Spec& spec_;
    std::size_t batch_;
};

// The CLI's flags, set from Python's options (name -> the flag's text).
struct Flags {
    cli::PolicyFlags policy;
    cli::SearchFlags search;
};

std::uint64_t count(const std::string& name, const std::string& v) {
    if (v.empty() || v.size() > 19 || v.find_first_not_of("0123456789") != std::string::npos)
        throw Error(name, "'" + v + "' is not a non-negative integer");
    return std::stoull(v);
}

double number(const std::string& name, const std::string& v) {
    std::size_t used = 0;
    double d = 0;
    try {
        d = std::stod(v, &used);
    } catch (const std::exception&) {
        used = 0;
    }
    if (used == 0 || used != v.size()) throw Error(name, "'" + v + "' is not a number");
    return d;
}

// Each option: its name (a CLI flag in snake case) and how its text sets the flags.
using Setter = void (*)(Flags&, const std::string& name, const std::string& v);
struct Option {
    const char* name;
    Setter set;
};
constexpr Option kOptions[] = {
    {"mode", [](Flags& f, const std::string&, const std::string& v) { f.search.mode = v; }},
    {"cf_search", [](Flags& f, const std::string&, const std::string& v) { f.search.cf_search = v; }},
    {"engine", [](Flags& f, const std::string&, const std::string& v) { f.search.engine = v; }},
    {"region_output", [](Flags& f, const std::string&, const std::string& v) { f.search.region_output = v; }},
    {"max_memory", [](Flags& f, const std::string&, const std::string& v) { f.search.max_memory = v; }},
    {"target", [](Flags& f, const std::string&, const std::string& v) { f.search.targets.push_back(v); }},
    {"max_distance", [](Flags& f, const std::string& n, const std::string& v) { f.search.max_distance = count(n, v); }},
    {"max_expanded", [](Flags& f, const std::string& n, const std::string& v) { f.search.max_expanded = count(n, v); }},
    {"max_policy_queries",
     [](Flags& f, const std::string& n, const std::string& v) { f.search.max_policy_queries = count(n, v); }},
    {"max_depth", [](Flags& f, const std::string& n, const std::string& v) { f.search.max_depth = count(n, v); }},
    {"jobs",
     [](Flags& f, const std::string& n, const std::string& v) {
         const std::uint64_t jobs = count(n, v);
         if (jobs > UINT_MAX) throw Error(n, "'" + v + "' is out of range");
         f.search.jobs = static_cast<unsigned>(jobs);
     }},
    {"time_limit", [](Flags& f, const std::string& n, const std::string& v) { f.search.time_limit = number(n, v); }},
    {"min_margin", [](Flags& f, const std::string& n, const std::string& v) { f.policy.min_margin = number(n, v); }},
    {"batch_size", [](Flags& f, const std::string& n, const std::string& v) { f.policy.batch_size = count(n, v); }},
    {"materialize", [](Flags& f, const std::string&, const std::string& v) { f.policy.materialize = v; }},
    {"backend", [](Flags& f, const std::string&, const std::string& v) { f.policy.backend = v; }},
    {"encoding", [](Flags& f, const std::string&, const std::string& v) { f.policy.encoding = v; }},
    {"onnx_input", [](Flags& f, const std::string&, const std::string& v) { f.policy.onnx_input = v; }},
    {"onnx_output", [](Flags& f, const std::string&, const std::string& v) { f.policy.onnx_output = v; }},
    {"action_from", [](Flags& f, const std::string&, const std::string& v) { f.policy.action_from = v; }},
    {"policy_format", [](Flags& f, const std::string&, const std::string& v) { f.policy.policy_format = v; }},
    {"agent", [](Flags& f, const std::string&, const std::string& v) { f.policy.agent = v; }},
    {"policy_timeout",
     [](Flags& f, const std::string& n, const std::string& v) { f.policy.policy_timeout = number(n, v); }},
};

Flags flags_from(const std::vector<std::pair<std::string, std::string>>& options) {
    Flags f;
    for (const auto& [key, v] : options) {
        const auto* option =
            std::find_if(std::begin(kOptions), std::end(kOptions), [&key](const Option& o) { return key == o.name; });
        if (option == std::end(kOptions)) {
            std::vector<std::string> names;
            for (const Option& o : kOptions) names.push_back(o.name);
            throw Error(key, "is not an option of rrcf",
                        did_you_mean(key, names) + "the CLI's flags in snake case: mode, max_distance, ...");
        }
        option->set(f, key, v);
    }
    return f;
}

// A spec from its file, or from YAML text (Spec.from_dict), with --min-margin's action.
Spec spec_of(const std::string& path, const std::string& yaml, const cli::PolicyFlags& flags) {
    Spec s = yaml.empty() ? load_spec(path) : parse_spec(yaml, path);
    return flags.min_margin ? with_no_clear_winner(std::move(s), path) : s;
}

// The policy behind its file, or the callable (behind a cache, as a network).
struct LoadedPolicy {
    PolicyFile file;
    std::unique_ptr<Policy> policy;
    CallablePolicy* callable = nullptr;
};

// A callable is cached (a search asks a state once) unless `cached` is false (an atlas asks each state once itself).
LoadedPolicy load(const Spec& spec, nb::handle policy, const PolicyOptions& options, const std::string& format,
                  bool cached = true) {
    LoadedPolicy out;
    if (nb::isinstance<nb::str>(policy)) {
        out.file = identify_policy_file(nb::cast<std::string>(policy), format);
        out.policy = cli::with_test_signal(load_policy(spec, out.file, options));  // RRCF_TEST_SIGNAL_AFTER, as the CLI
        return out;
    }
    if (options.min_margin) throw Error("min_margin", "needs a network's scores; a callable gives only actions");
    auto callable = std::make_unique<CallablePolicy>(nb::borrow(policy), spec, options.batch_size);
    out.callable = callable.get();
    out.file = {"<python callable>", "python", ""};
    if (cached)
        out.policy = std::make_unique<CachedPolicy>(std::move(callable), spec.space.size);
    else
        out.policy = std::move(callable);
    return out;
}

// Runs f with the GIL released, Ctrl-C caught for its length: the callable's
// own exception is raised again as it was, an interrupt as KeyboardInterrupt.
template <class F>
auto without_gil(std::span<LoadedPolicy> policies, const InterruptScope& interrupt, F&& f) {
    try {
        auto result = [&] {
            nb::gil_scoped_release release;
            return f();
        }();
        interrupt.raise_if_interrupted();
        return result;
    } catch (const Error&) {
        for (LoadedPolicy& p : policies)
            if (p.callable && p.callable->raised) {
                nb::python_error e = *p.callable->raised;
                p.callable->raised.reset();
                throw e;
            }
        interrupt.raise_if_interrupted();
        throw;
    }
}
template <class F>
auto without_gil(LoadedPolicy& p, const InterruptScope& interrupt, F&& f) {
    return without_gil(std::span<LoadedPolicy>(&p, 1), interrupt, std::forward<F>(f));
}

StateIndex seed_of(const Spec& spec, nb::handle state) {
    if (nb::isinstance<nb::int_>(state)) {
        const long long i = nb::cast<long long>(state);
        if (i < 0 || static_cast<StateIndex>(i) >= spec.space.size)
            throw Error("--state", "index " + std::to_string(i) + " is outside the space of " +
                                       std::to_string(spec.space.size) + " states");
        return static_cast<StateIndex>(i);
    }
    if (nb::isinstance<nb::str>(state)) return parse_state(spec.space, nb::cast<std::string>(state), "--state");
    std::vector<std::uint64_t> positions;  // a tuple of positions, one per factor
    for (nb::handle p : state) {
        const long long v = nb::cast<long long>(nb::int_(p));
        const std::size_t j = positions.size();
        if (j >= spec.space.factors.size() || v < 0 || static_cast<std::uint64_t>(v) >= spec.space.factors[j].size)
            throw Error("--state",
                        "positions " + nb::cast<std::string>(nb::repr(state)) + " are not a state of the space",
                        "one position per factor, each from 0 to the factor's size - 1");
        positions.push_back(static_cast<std::uint64_t>(v));
    }
    if (positions.size() != spec.space.factors.size())
        throw Error("--state", "positions " + nb::cast<std::string>(nb::repr(state)) + " are not a state of the space",
                    "one position per factor");
    return state_index(spec.space, positions);
}

// The seeds given from Python, each a valid state of the spec.
std::vector<StateIndex> seeds_of(const Spec& spec, const std::vector<nb::object>& states) {
    std::vector<StateIndex> seeds;
    for (const nb::object& s : states) {
        seeds.push_back(seed_of(spec, s));
        if (auto why = invalid_reason(spec.space, spec.validity, seeds.back()))
            throw Error("--state", "the seed state " + *why, "give a valid state");
    }
    return seeds;
}

// Each state explained in turn with one policy (one answer cache): the reports' JSON texts.
std::vector<std::string> explain_json(const std::string& spec_path, const std::string& spec_yaml, nb::handle policy,
                                      const std::vector<nb::object>& states,
                                      const std::vector<std::pair<std::string, std::string>>& options) {
    const Flags f = flags_from(options);
    const Spec spec = spec_of(spec_path, spec_yaml, f.policy);
    const InterruptScope interrupt;
    PolicyOptions popt = f.policy.options();
    popt.interrupt = interrupt.flag();
    popt.jobs = f.search.jobs;
    const std::vector<StateIndex> seeds = seeds_of(spec, states);
    const auto validity = make_state_filter(spec.space, spec.validity);
    SearchOptions o = f.search.options(popt, spec);
    o.validity = validity.get();
    o.interrupt = interrupt.flag();
    LoadedPolicy p = load(spec, policy, popt, f.policy.policy_format);
    return without_gil(p, interrupt, [&] {
        std::vector<std::string> reports;
        for (const StateIndex seed : seeds) {
            const Explanation ex = explain(spec.space, *p.policy, seed, o);
            if (o.interrupt && o.interrupt->load()) break;
            const ReportInput in{spec,
                                 p.file,
                                 o,
                                 ex,
                                 f.search.output(),
                                 "",
                                 p.policy->settings(),
                                 false,
                                 decision_margin(*p.policy, spec, ex.seed, ex.seed_action)};
            reports.push_back(json_report(in));
        }
        return reports;
    });
}

// The atlas of every valid state, written to `dir` (a directory that must not
// exist) by the CLI's writer: the same files, byte for byte, as `rrcf atlas --out`.
void atlas_dir(const std::string& spec_path, const std::string& spec_yaml, nb::handle policy, const std::string& dir,
               bool margins, const std::vector<std::pair<std::string, std::string>>& options) {
    const Flags f = flags_from(options);
    const Spec spec = spec_of(spec_path, spec_yaml, f.policy);
    const InterruptScope interrupt;
    PolicyOptions popt = f.policy.options();
    popt.materialize = Materialize::never;  // the atlas asks every state once itself
    popt.interrupt = interrupt.flag();
    check_atlas_dir(dir, false);
    cli::check_atlas_memory(spec, atlas_memory_bytes(spec.space, spec.actions.size()), 1, "spec",
                            "explain seeds with rrcf.explain or rrcf.batch instead");
    const auto validity = make_state_filter(spec.space, spec.validity);
    LoadedPolicy p = load(spec, policy, popt, f.policy.policy_format, false);
    AtlasOptions o;
    o.jobs = f.search.jobs ? f.search.jobs : 1;
    o.validity = validity.get();
    // As the CLI's; a callable splits its own calls by batch_size.
    o.batch_size = p.callable ? std::size_t{1} << 16 : cli::atlas_batch_size(p.file, popt);
    o.interrupt = interrupt.flag();
    without_gil(p, interrupt, [&] {
        const AtlasMargins margin_of = margins ? atlas_margins(*p.policy, spec, popt.batch_size) : AtlasMargins();
        Atlas atlas;
        try {
            atlas = compute_atlas(spec.space, *p.policy, o);
        } catch (const std::invalid_argument& e) {
            throw Error(spec.path, e.what(), "an atlas needs a smaller space");
        }
        if (!atlas.interrupted)
            write_atlas_dir(dir, {spec, p.file, p.policy->settings(), atlas, margin_of}, false, o.interrupt);
        return 0;
    });
}

// Policies side by side on the seeds (and over every valid state with `all`):
// rrcf compare's JSON (rrcf.compare/1). `policies` are (name, policy) pairs.
std::string compare_json(const std::string& spec_path, const std::string& spec_yaml,
                         const std::vector<std::pair<std::string, nb::object>>& policies,
                         const std::vector<nb::object>& states, bool all,
                         const std::vector<std::pair<std::string, std::string>>& options) {
    const Flags f = flags_from(options);
    const Spec spec = spec_of(spec_path, spec_yaml, f.policy);
    if (policies.size() < 2) throw Error("policies", "compare needs two or more policies", "give two");
    const InterruptScope interrupt;
    PolicyOptions popt = f.policy.options();
    popt.interrupt = interrupt.flag();
    const std::vector<StateIndex> seeds = seeds_of(spec, states);
    if (seeds.empty() && !all) throw Error("compare", "nothing to compare", "give states, or all=True");
    const auto validity = make_state_filter(spec.space, spec.validity);
    SearchOptions o = f.search.options(popt, spec);
    o.validity = validity.get();
    o.interrupt = interrupt.flag();
    if (all)
        cli::check_atlas_memory(spec, atlas_memory_bytes(spec.space, spec.actions.size(), policies.size()),
                                policies.size(), "all", "compare seeds instead");
    std::vector<LoadedPolicy> loaded;
    Comparison c{spec, {}, {}, std::nullopt, o.cf_search};
    for (const auto& [name, policy] : policies) {
        for (const ComparedPolicy& seen : c.policies)
            if (seen.name == name) throw Error("policies", "two policies are named '" + name + "'", "name them apart");
        loaded.push_back(load(spec, policy, popt, f.policy.policy_format));
        c.policies.push_back({name, loaded.back().file});
    }
    return without_gil(loaded, interrupt, [&] {
        for (const StateIndex seed : seeds) {
            c.seeds.push_back({seed, {}});
            for (LoadedPolicy& p : loaded) {
                const Explanation ex = explain(spec.space, *p.policy, seed, o);
                if (ex.stopped) return std::string();
                c.seeds.back().results.push_back(
                    {ex.seed_action, ex.region_size(), ex.rho, ex.status, ex.metric_minimal, ex.minimal});
            }
        }
        if (all) {
            std::vector<Atlas> atlases;
            for (LoadedPolicy& p : loaded) {
                AtlasOptions ao;
                ao.validity = validity.get();
                ao.batch_size = std::max<std::size_t>(popt.batch_size, 1);
                ao.interrupt = interrupt.flag();
                atlases.push_back(compute_atlas(spec.space, *p.policy, ao));
                if (atlases.back().interrupted) return std::string();
            }
            std::vector<const Atlas*> pointers;
            for (const Atlas& a : atlases) pointers.push_back(&a);
            c.global = compare_atlases(pointers);
        }
        return comparison_json(c);
    });
}

// The spec's name, factor names, actions, state count and factor sizes (for Spec's attributes).
nb::tuple spec_info(const std::string& spec_path, const std::string& spec_yaml) {
    const Spec spec = spec_of(spec_path, spec_yaml, {});
    std::vector<std::string> factors;
    std::vector<std::uint64_t> sizes;
    for (const auto& factor : spec.space.factors) {
        factors.push_back(factor.name);
        sizes.push_back(factor.size);
    }
    return nb::make_tuple(spec.name, factors, spec.actions, spec.space.size, sizes);
}

nb::tuple verify_json(const std::string& report, const std::string& spec_path, const std::string& spec_yaml,
                      nb::handle policy, const std::vector<std::pair<std::string, std::string>>& options) {
    const Flags f = flags_from(options);
    const Spec spec = spec_of(spec_path, spec_yaml, f.policy);
    const StoredReport stored = read_report(report, spec, "report");
    const InterruptScope interrupt;
    PolicyOptions popt = options_to_reproduce(stored, f.policy.options());
    popt.interrupt = interrupt.flag();
    LoadedPolicy p = load(spec, policy, popt, f.policy.policy_format);
    const VerifyResult r = without_gil(p, interrupt, [&] { return verify_report(spec, *p.policy, stored); });
    return nb::make_tuple(r.holds, r.false_claim, r.checked, r.unchecked);
}

}  // namespace

NB_MODULE(_rrcf, m) {
    static nb::exception<Error> error(m, "Error", PyExc_ValueError);
    nb::register_exception_translator([](const std::exception_ptr& p, void*) {
        try {
            std::rethrow_exception(p);
        } catch (const Error& e) {
            PyErr_SetString(error.ptr(), e.one_line().c_str());
        }
    });
    m.def("explain_json", &explain_json);
    m.def("verify_json", &verify_json);
    m.def("atlas_dir", &atlas_dir);
    m.def("compare_json", &compare_json);
    m.def("spec_info", &spec_info);
    m.attr("version") = kVersion;
}
