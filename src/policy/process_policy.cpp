// Process policies: a program that answers states on its stdin/stdout, in the
// protocol rrcf.policy/1 (docs/policies.md#process-policies). Started once per
// load; the cache in front of it (policy_file.cpp) asks every state once.
#include <nlohmann/json.hpp>

#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "rrcf/error.hpp"
#include "rrcf/policy_file.hpp"
#include "spec/yaml_util.hpp"
#include "util/child_process.hpp"
#include "util/files.hpp"

namespace rrcf {

namespace {

using Json = nlohmann::json;
constexpr const char* kProtocol = "rrcf.policy/1";
constexpr double kDefaultTimeout = 60;
constexpr std::size_t kMaxJsonLine = std::size_t{64} << 20;  // a reply line past this is garbage

enum class Framing { binary, json };
inline constexpr Named<Framing> kFramingNames[] = {{Framing::binary, "binary"}, {Framing::json, "json"}};
constexpr NameTable<Framing> names_of(Framing) { return {"framing", kFramingNames}; }

// What to run, from `exec:CMD` or an .exec.yaml file.
struct Program {
    std::vector<std::string> argv;
    std::string cwd;
    std::string shown;  // the command as the user wrote it, for messages
    std::optional<double> timeout_s;
};

Program program_from_text(const std::string& path) {
    Program p;
    p.shown = path.substr(std::strlen(kExecPrefix));
    if (p.shown.find_first_not_of(" \t") == std::string::npos)
        throw Error(path, "the command is empty", "e.g. --policy 'exec:python3 my_policy.py'");
    // A simple command (no shell syntax) replaces the shell, so that the child
    // rrcf watches is the program itself and its exit status and signal are its own.
    const bool simple = p.shown.find_first_of(";&|<>()$`\\\"'\n*?[]{}~#=!") == std::string::npos;
    p.argv = {"/bin/sh", "-c", (simple ? "exec " : "") + p.shown};
    return p;
}

// command: [program, args...], timeout: seconds; run in the file's directory.
Program program_from_file(const std::string& path) {
    const yaml::Reader r{path};
    const YAML::Node root = yaml::parse(files::read(path, "check the path given to --policy"), path);
    r.require_map(root, "a process policy file");
    r.only_keys(root, {"command", "timeout"}, "a process policy file");
    if (!root["command"]) r.fail(root, "missing key 'command'", "command: [python3, my_policy.py]");
    const YAML::Node command = root["command"];
    r.require_sequence(command, "'command'");
    Program p;
    for (const YAML::Node& word : command) p.argv.push_back(r.string(word, "a word of 'command'"));
    if (p.argv.empty() || p.argv[0].empty()) r.fail(command, "'command' is empty", "command: [python3, my_policy.py]");
    for (const std::string& w : p.argv) p.shown += (p.shown.empty() ? "" : " ") + w;
    if (root["timeout"]) {
        const YAML::Node& t = root["timeout"];
        double seconds = 0;
        if (!t.IsScalar() || !YAML::convert<double>::decode(t, seconds) || !std::isfinite(seconds) || seconds <= 0)
            r.fail(t, "'timeout' must be a positive number of seconds", "e.g. timeout: 120");
        p.timeout_s = seconds;
    }
    const std::filesystem::path dir = std::filesystem::path(path).parent_path();
    p.cwd = dir.empty() ? "." : dir.string();
    return p;
}

std::string seconds_text(double s) {
    std::ostringstream out;
    out << s;
    return out.str();
}

Json handshake_of(const Spec& spec, std::optional<std::size_t> agent) {
    Json factors = Json::array();
    for (std::size_t j = 0; j < spec.space.factors.size(); ++j) {
        const Factor& f = spec.space.factors[j];
        Json factor = {{"name", f.name},
                       {"kind", to_string(f.kind)},
                       {"size", f.size},
                       {"stride", spec.space.strides[j]},
                       {"frozen", f.frozen}};
        if (f.kind == FactorKind::numeric) factor["lo"] = f.lo;
        if (!f.labels.empty()) factor["labels"] = f.labels;
        factors.push_back(std::move(factor));
    }
    Json hello = {{"protocol", kProtocol}, {"spec", spec.name},       {"states", spec.space.size},
                  {"factors", factors},    {"actions", spec.actions}, {"framings", {"binary", "json"}},
                  {"agent", nullptr}};
    if (agent) hello["agent"] = {{"index", *agent}, {"name", spec.agents[*agent]}};
    return hello;
}

class ProcessPolicy final : public Policy {
public:
    ProcessPolicy(const Spec& spec, std::string path, Program program, const PolicyOptions& options)
        : space_(spec.space), spec_(spec), path_(std::move(path)), program_(std::move(program)),
          interrupt_(options.interrupt) {
        timeout_s_ = options.policy_timeout_s.value_or(program_.timeout_s.value_or(kDefaultTimeout));
        timeout_source_ = options.policy_timeout_s ? SettingSource::flag
                          : program_.timeout_s     ? SettingSource::file
                                                   : SettingSource::defaulted;
        for (const Factor& f : space_.factors)
            if (f.size > (std::uint64_t{1} << 32))
                throw Error(path_,
                            "factor '" + f.name + "' has more than 2^32 values; the protocol sends 32-bit positions",
                            "give the factor a smaller domain");
        agent_ = agent_index(spec, options.agent);
        try {
            child_ = std::make_unique<ChildProcess>(program_.argv, program_.cwd);
        } catch (const ChildFailure& f) {
            fail(f);
        }
        greet();
    }

    void act(std::span<const StateIndex> states, std::span<ActionId> actions) override {
        if (states.empty()) return;
        framing_ == Framing::binary ? act_binary(states, actions) : act_json(states, actions);
    }

    std::vector<PolicySetting> settings() const override {
        std::vector<PolicySetting> out = {
            {"command", program_.shown, path_.starts_with(kExecPrefix) ? SettingSource::flag : SettingSource::file},
            {"protocol", kProtocol, SettingSource::program},
            {"framing", std::string(to_string(framing_)), SettingSource::program}};
        if (!name_.empty()) out.push_back({"name", name_, SettingSource::program});
        if (agent_ && !spec_.agents.empty()) out.push_back({"agent", spec_.agents[*agent_], SettingSource::flag});
        out.push_back({"timeout_s", seconds_text(timeout_s_), timeout_source_});
        return out;
    }

private:
    [[noreturn]] void fail(const ChildFailure& f) const {
        const std::string tail = child_ ? child_->stderr_tail() : std::string();
        throw Error(path_, "the policy program " + f.what + (tail.empty() ? "" : "; its stderr: " + tail),
                    f.kind == ChildFailure::timed_out ? "raise --policy-timeout, or make the program answer every line"
                    : f.kind == ChildFailure::interrupted ? "interrupted by a signal"
                                                          : "run the command by hand to see it fail");
    }

    [[noreturn]] void garbage(const std::string& what) const {
        const std::string tail = child_->stderr_tail();
        throw Error(path_, "the policy program " + what + (tail.empty() ? "" : "; its stderr: " + tail),
                    "see docs/policies.md#process-policies; the program must print only protocol lines to stdout "
                    "(logs go to stderr)");
    }

    void exchange(std::string_view request, std::string& reply, const std::function<bool(const std::string&)>& done) {
        reply.clear();
        try {
            child_->exchange(request, reply, done,
                             std::chrono::milliseconds(static_cast<std::int64_t>(std::ceil(timeout_s_ * 1000))),
                             interrupt_);
        } catch (const ChildFailure& f) {
            fail(f);
        }
    }

    static bool has_line(const std::string& r) { return r.find('\n') != std::string::npos || r.size() > kMaxJsonLine; }

    // One JSON line from the program: nothing after it, a JSON value.
    Json json_line(const std::string& reply, const char* what) const {
        const std::size_t nl = reply.find('\n');
        if (nl == std::string::npos) garbage("wrote a " + std::string(what) + " line longer than 64 MiB");
        if (nl + 1 != reply.size()) garbage("wrote more than one line as its " + std::string(what));
        Json j = Json::parse(reply.begin(), reply.begin() + static_cast<std::ptrdiff_t>(nl), nullptr, false);
        if (j.is_discarded()) garbage("wrote " + shown(reply.substr(0, nl)) + " as its " + what + ", not JSON");
        return j;
    }

    static std::string shown(std::string text) {
        if (text.size() > 60) text = text.substr(0, 60) + "...";
        std::string out = "'";
        for (unsigned char c : text) out += c < 0x20 || c >= 0x7f ? '?' : static_cast<char>(c);
        return out + "'";
    }

    void greet() {
        std::string reply;
        exchange(handshake_of(spec_, agent_).dump() + "\n", reply, has_line);
        const Json hello = json_line(reply, "handshake");
        if (!hello.is_object() || !hello.contains("protocol"))
            garbage("answered the handshake with " + shown(reply.substr(0, reply.size() - 1)) +
                    ", not {\"protocol\": \"" + kProtocol + "\", ...}");
        if (hello["protocol"] != kProtocol)
            garbage("speaks protocol " + hello["protocol"].dump() + ", rrcf speaks " + kProtocol);
        const Json framing = hello.value("framing", Json("binary"));
        const auto f = framing.is_string() ? from_name<Framing>(framing.get<std::string>()) : std::nullopt;
        if (!f) garbage("asked for framing " + framing.dump() + "; rrcf offers \"binary\" and \"json\"");
        framing_ = *f;
        if (hello.contains("name")) {
            if (!hello["name"].is_string()) garbage("gave a name that is not a string");
            name_ = hello["name"].get<std::string>();
        }
    }

    // Request: u32 count, then count x factors u32 positions; reply: count i32 actions. All little-endian.
    void act_binary(std::span<const StateIndex> states, std::span<ActionId> actions) {
        const std::size_t k = space_.factors.size();
        request_.resize(4 + states.size() * k * 4);
        put32(request_.data(), static_cast<std::uint32_t>(states.size()));
        char* at = request_.data() + 4;
        for (StateIndex s : states)
            for (std::size_t j = 0; j < k; ++j, at += 4) put32(at, static_cast<std::uint32_t>(position(space_, s, j)));
        const std::size_t expected = states.size() * 4;
        exchange(request_, reply_, [expected](const std::string& r) { return r.size() >= expected; });
        if (reply_.size() > expected)
            garbage("wrote " + std::to_string(reply_.size() - expected) + " bytes more than the " +
                    std::to_string(states.size()) + " actions asked");
        for (std::size_t i = 0; i < states.size(); ++i) {
            std::uint32_t raw;
            std::memcpy(&raw, reply_.data() + 4 * i, 4);
            if constexpr (std::endian::native == std::endian::big) raw = __builtin_bswap32(raw);
            actions[i] = checked(static_cast<std::int64_t>(static_cast<std::int32_t>(raw)), states[i]);
        }
    }

    // Request: one line [[p0,p1,...],...]; reply: one line [a0, a1, ...] of indices or labels.
    void act_json(std::span<const StateIndex> states, std::span<ActionId> actions) {
        const std::size_t k = space_.factors.size();
        request_.clear();
        request_ += '[';
        for (std::size_t i = 0; i < states.size(); ++i) {
            request_ += i ? ",[" : "[";
            for (std::size_t j = 0; j < k; ++j)
                request_ += (j ? "," : "") + std::to_string(position(space_, states[i], j));
            request_ += ']';
        }
        request_ += "]\n";
        exchange(request_, reply_, has_line);
        const Json answer = json_line(reply_, "answer");
        if (!answer.is_array() || answer.size() != states.size())
            garbage("answered " + std::to_string(states.size()) + " states with " +
                    (answer.is_array() ? std::to_string(answer.size()) + " actions"
                                       : shown(reply_.substr(0, reply_.size() - 1))));
        for (std::size_t i = 0; i < states.size(); ++i) {
            const Json& a = answer[i];
            if (a.is_number_integer()) {
                actions[i] = checked(a.get<std::int64_t>(), states[i]);
            } else if (a.is_string()) {
                const auto it = std::find(spec_.actions.begin(), spec_.actions.end(), a.get<std::string>());
                if (it == spec_.actions.end())
                    garbage("chose the unknown action " + a.dump() + " for state " + state_text(space_, states[i]));
                actions[i] = static_cast<ActionId>(it - spec_.actions.begin());
            } else {
                garbage("answered " + a.dump() + " for state " + state_text(space_, states[i]) +
                        ", not an action index or label");
            }
        }
    }

    ActionId checked(std::int64_t a, StateIndex s) const {
        if (a < 0 || static_cast<std::uint64_t>(a) >= spec_.actions.size())
            garbage("chose action " + std::to_string(a) + " for state " + state_text(space_, s) + ", outside the " +
                    std::to_string(spec_.actions.size()) + " declared actions");
        return static_cast<ActionId>(a);
    }

    static void put32(char* at, std::uint32_t v) {
        if constexpr (std::endian::native == std::endian::big) v = __builtin_bswap32(v);
        std::memcpy(at, &v, 4);
    }

    const Space& space_;
    const Spec& spec_;
    std::string path_;
    Program program_;
    const std::atomic<bool>* interrupt_;
    double timeout_s_ = kDefaultTimeout;
    SettingSource timeout_source_ = SettingSource::defaulted;
    std::optional<std::size_t> agent_;
    std::unique_ptr<ChildProcess> child_;
    Framing framing_ = Framing::binary;
    std::string name_;
    std::string request_, reply_;
};

}  // namespace

std::unique_ptr<Policy> load_process_policy(const Spec& spec, const std::string& path, const PolicyOptions& options) {
    Program program = path.starts_with(kExecPrefix) ? program_from_text(path) : program_from_file(path);
    return std::make_unique<ProcessPolicy>(spec, path, std::move(program), options);
}

}  // namespace rrcf
