// Process policies: a program that answers states on its stdin/stdout, in the
// protocol rrcf.policy/1 (process_protocol.hpp). Started once per load; the
// cache in front of it (policy_file.cpp) asks every state once.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <set>
#include <sstream>
#include <thread>

#include "policy/process_protocol.hpp"
#include "rrcf/error.hpp"
#include "rrcf/policy_file.hpp"
#include "spec/yaml_util.hpp"
#include "util/child_process.hpp"
#include "util/files.hpp"

namespace rrcf {

namespace {

constexpr double kDefaultTimeout = 60;
constexpr std::chrono::milliseconds kSignalGrace{1000};  // for rrcf's own signal after its program's
constexpr double kMaxTimeout = 1e6;                      // seconds (11 days): past this a deadline overflows the clock

// What to run, from `exec:CMD` or an .exec.yaml file.
struct Program {
    std::vector<std::string> argv;
    std::string cwd;
    std::string shown;  // the command as the user wrote it, for messages
    std::optional<double> timeout_s;
    std::vector<std::pair<std::string, std::string>> env;  // set for the program, over rrcf's own environment
    std::vector<std::string> words;                        // of the command: those naming files are hashed
    std::vector<std::pair<std::string, int>> files;        // `files:` of an .exec.yaml, with their lines
};

Program program_from_text(const std::string& path) {
    Program p;
    p.shown = path.substr(std::strlen(kExecPrefix));
    if (p.shown.find_first_not_of(" \t\r\n") == std::string::npos)
        throw Error(path, "the command is empty", "e.g. --policy 'exec:python3 my_policy.py'");
    // A simple command (one program, its arguments quoted, expanded or
    // redirected as the shell does) replaces the shell, so that the child rrcf
    // watches is the program itself and its exit status and signal are its own.
    // A list, pipeline or group, an assignment or a builtin first cannot be
    // exec'd: the shell stays, and the warden (util/child_process.hpp) still
    // ends the program with rrcf.
    static const std::set<std::string> kShellWords = {
        ".",      "alias",  "break", "case",  "cd",       "continue", "eval",  "exec",  "exit",
        "export", "for",    "if",    "read",  "readonly", "return",   "set",   "shift", "times",
        "trap",   "ulimit", "umask", "unset", "until",    "wait",     "while", "source"};
    const std::string first = p.shown.substr(p.shown.find_first_not_of(" \t"));
    const std::string first_word = first.substr(0, first.find_first_of(" \t"));
    const bool simple = p.shown.find_first_of(";&|()`\n\r{}!") == std::string::npos &&
                        first_word.find_first_of("=\"'\\$") == std::string::npos && !kShellWords.count(first_word);
    p.argv = {"/bin/sh", "-c", (simple ? "exec " : "") + p.shown};
    std::string word;
    for (char c : p.shown + " ") {  // whitespace-separated, quotes dropped: a guess at the files it names
        if (c == ' ' || c == '\t' || c == '\n') {
            if (!word.empty()) p.words.push_back(word);
            word.clear();
        } else if (c != '"' && c != '\'') {
            word += c;
        }
    }
    return p;
}

// command: [program, args...], timeout: seconds; run in the file's directory.
Program program_from_file(const std::string& path) {
    const yaml::Reader r{path};
    const YAML::Node root = yaml::parse(files::read(path, "check the path given to --policy"), path);
    r.require_map(root, "a process policy file");
    r.only_keys(root, {"command", "timeout", "env", "files"}, "a process policy file");
    if (!root["command"]) r.fail(root, "missing key 'command'", "command: [python3, my_policy.py]");
    const YAML::Node command = root["command"];
    r.require_sequence(command, "'command'");
    Program p;
    for (const YAML::Node& word : command) {
        p.argv.push_back(r.string(word, "a word of 'command'"));
        if (p.argv.back().find('\0') != std::string::npos) r.fail(word, "a word of 'command' holds a NUL byte");
    }
    if (p.argv.empty() || p.argv[0].empty()) r.fail(command, "'command' is empty", "command: [python3, my_policy.py]");
    for (const std::string& w : p.argv) p.shown += (p.shown.empty() ? "" : " ") + w;
    p.words = p.argv;
    if (const YAML::Node env = root["env"]) {
        r.require_map(env, "'env'");
        for (const auto& kv : env) {
            const std::string name = r.string(kv.first, "an 'env' name");
            if (name.find_first_of("=\0") != std::string::npos) r.fail(kv.first, "an 'env' name holds '=' or NUL");
            const std::string value = kv.second.IsScalar() ? kv.second.Scalar() : "";
            if (!kv.second.IsScalar() || value.find('\0') != std::string::npos)
                r.fail(kv.second, "the value of env '" + name + "' must be a string without NUL bytes");
            p.env.emplace_back(name, value);
        }
    }
    if (const YAML::Node list = root["files"]) {
        r.require_sequence(list, "'files'");
        for (const YAML::Node& f : list) p.files.emplace_back(r.string(f, "each of 'files'"), yaml::line_of(f));
    }
    if (root["timeout"]) {
        const YAML::Node& t = root["timeout"];
        double seconds = 0;
        if (!t.IsScalar() || !YAML::convert<double>::decode(t, seconds) || !std::isfinite(seconds) || seconds <= 0 ||
            seconds > kMaxTimeout)
            r.fail(t, "'timeout' must be a positive number of seconds, at most 1000000", "e.g. timeout: 120");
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

class ProcessPolicy final : public Policy {
public:
    ProcessPolicy(const Spec& spec, std::string path, Program program, const PolicyOptions& options)
        : spec_(spec), path_(std::move(path)), program_(std::move(program)), interrupt_(options.interrupt),
          batch_(std::max<std::size_t>(options.batch_size, 1)) {
        timeout_s_ = options.policy_timeout_s.value_or(program_.timeout_s.value_or(kDefaultTimeout));
        timeout_source_ = options.policy_timeout_s ? SettingSource::flag
                          : program_.timeout_s     ? SettingSource::file
                                                   : SettingSource::defaulted;
        agent_ = agent_index(spec, options.agent);
        if (const Factor* f = protocol::too_large_factor(spec.space))
            throw Error(spec.path, "factor '" + f->name + "' has more than 2^32 values, too many for a policy program",
                        "the protocol sends 32-bit positions; give the factor a smaller domain");
        try {
            child_ = std::make_unique<ChildProcess>(program_.argv, program_.cwd, program_.env);
            exchange(protocol::handshake(spec_, agent_), protocol::hello_complete);
            hello_ = protocol::read_hello(reply_);
        } catch (const ChildFailure& f) {
            fail(f);
        } catch (const protocol::ProtocolError& e) {
            garbage(e);
        }
    }

    // In calls of at most --batch-size states (a whole space asked by check or
    // render too).
    void act(std::span<const StateIndex> states, std::span<ActionId> actions) override {
        for (std::size_t first = 0; first < states.size(); first += batch_) {
            const std::size_t n = std::min(batch_, states.size() - first);
            ask(states.subspan(first, n), actions.subspan(first, n));
        }
    }

    void ask(std::span<const StateIndex> states, std::span<ActionId> actions) {
        if (!broken_.empty()) {
            const std::string what = (interrupted_ ? "" : "earlier, ") + broken_;
            if (interrupted_) throw InterruptedError(path_, what, "interrupted by a signal");
            throw PolicyFailure(path_, what, "fix the program; see the first error");
        }
        const protocol::Framing framing = hello_.framing;
        const std::uint32_t id = ++requests_;
        protocol::encode(framing, spec_.space, id, states, request_);
        const std::size_t n = states.size();
        try {
            exchange(request_,
                     [this, framing, n](const std::string& r) { return protocol::complete(framing, spec_, r, n); });
            protocol::decode(framing, spec_, reply_, id, states, actions);
        } catch (const ChildFailure& f) {
            fail(f);
        } catch (const protocol::ProtocolError& e) {
            garbage(e);
        }
    }

    std::vector<PolicySetting> settings() const override {
        std::vector<PolicySetting> out = {
            {"command", program_.shown, path_.starts_with(kExecPrefix) ? SettingSource::flag : SettingSource::file},
            {"protocol", protocol::kName, SettingSource::program},
            {"framing", std::string(to_string(hello_.framing)), SettingSource::program}};
        if (!hello_.name.empty()) out.push_back({"name", hello_.name, SettingSource::program});
        out.push_back({"timeout_s", seconds_text(timeout_s_), timeout_source_});
        return out;
    }

private:
    // After any failure the program is out of step with rrcf (an answer may be
    // in flight): it is ended, and every later call fails with the first error.
    [[noreturn]] void give_up(const std::string& what, const std::string& hint, bool interrupted) {
        const std::string tail = child_ ? child_->stderr_tail() : std::string();
        const std::string message = "the policy program " + what + (tail.empty() ? "" : "; its stderr: " + tail);
        broken_ = message;
        interrupted_ = interrupted;
        child_.reset();
        if (interrupted) throw InterruptedError(path_, message, hint);
        throw PolicyFailure(path_, message, hint);
    }

    // A program killed by SIGTERM, SIGINT or SIGHUP while rrcf is signalled too
    // (a scheduler's scancel or time limit, a terminal's ^C reaching both): an
    // interruption, not the program's failure. The two signals arrive together;
    // rrcf's own is waited for a moment, since the program may die first.
    bool interrupted_with(const ChildFailure& f) const {
        if (f.kind != ChildFailure::exited || !interrupt_) return false;
        if (f.signal != SIGTERM && f.signal != SIGINT && f.signal != SIGHUP) return false;
        const auto until = std::chrono::steady_clock::now() + kSignalGrace;
        while (!interrupt_->load() && std::chrono::steady_clock::now() < until)
            std::this_thread::sleep_for(std::chrono::milliseconds(5));
        return interrupt_->load();
    }

    [[noreturn]] void fail(const ChildFailure& f) {
        if (interrupted_with(f))
            give_up("was interrupted (the signal that interrupted rrcf ended it too)", "interrupted by a signal", true);
        give_up(f.what,
                f.kind == ChildFailure::timed_out
                    ? (f.what.ends_with("(it wrote nothing)")
                           ? "does it flush stdout after each answer (Python: flush=True)? A program reading JSON "
                             "lines must answer the handshake with \"framing\": \"json\"; else raise --policy-timeout"
                           : "raise --policy-timeout, or make the program answer every call")
                : f.kind == ChildFailure::interrupted  ? "interrupted by a signal"
                : f.kind == ChildFailure::stray_output ? kStdoutHint
                                                       : "run the command by hand to see it fail",
                f.kind == ChildFailure::interrupted);
    }

    [[noreturn]] void garbage(const protocol::ProtocolError& e) { give_up(e.what, kStdoutHint, false); }

    void exchange(std::string_view request, const std::function<bool(const std::string&)>& done) {
        reply_.clear();
        child_->exchange(request, reply_, done,
                         std::chrono::milliseconds(static_cast<std::int64_t>(std::ceil(timeout_s_ * 1000))),
                         interrupt_);
    }

    static constexpr const char* kStdoutHint =
        "see docs/policies.md#process-policies; the program must print only protocol lines to stdout (logs go to "
        "stderr)";

    const Spec& spec_;
    std::string path_;
    Program program_;
    const std::atomic<bool>* interrupt_;
    double timeout_s_ = kDefaultTimeout;
    SettingSource timeout_source_ = SettingSource::defaulted;
    std::optional<std::size_t> agent_;
    std::size_t batch_;
    std::unique_ptr<ChildProcess> child_;
    protocol::Hello hello_;
    std::uint32_t requests_ = 0;
    std::string broken_;        // the first failure's message, once there was one
    bool interrupted_ = false;  // that failure was a signal
    std::string request_, reply_;
};

}  // namespace

// What identifies a program's answers: the command (or the .exec.yaml's bytes),
// and the bytes of every file it names (its script, its weights) or lists
// under `files:`; so a checkpoint or a batch of an edited program is refused.
std::string process_policy_identity(const std::string& path) {
    const bool inline_command = path.starts_with(kExecPrefix);
    const Program p = inline_command ? program_from_text(path) : program_from_file(path);
    std::string text = inline_command ? path : files::read(path, "check the path given to --policy");
    const std::filesystem::path dir = p.cwd.empty() ? std::filesystem::path(".") : std::filesystem::path(p.cwd);
    std::error_code ec;
    for (const std::string& word : p.words) {
        const std::filesystem::path f = dir / word;
        if (std::filesystem::is_regular_file(f, ec)) text += "\n" + word + " " + files::sha256(f.string());
    }
    for (const auto& [name, line] : p.files) {
        const std::filesystem::path f = dir / name;
        if (!std::filesystem::is_regular_file(f, ec))
            throw Error(path, line, "'" + name + "' under files: is not a file", "list the files the program reads");
        text += "\nfile " + name + " " + files::sha256(f.string());
    }
    return files::sha256_of_bytes(text);
}

std::unique_ptr<Policy> load_process_policy(const Spec& spec, const std::string& path, const PolicyOptions& options) {
    Program program = path.starts_with(kExecPrefix) ? program_from_text(path) : program_from_file(path);
    return std::make_unique<ProcessPolicy>(spec, path, std::move(program), options);
}

}  // namespace rrcf
