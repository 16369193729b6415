#include "rrcf/policy_file.hpp"

#include <filesystem>
#include <sstream>

#include "policy/formats.hpp"
#include "rrcf/cached_policy.hpp"
#include "rrcf/clear_winner.hpp"
#include "rrcf/error.hpp"
#include "util/files.hpp"

namespace rrcf {

namespace {

std::vector<std::string> extensions_of(const PolicyFormatInfo& f) {
    std::vector<std::string> out;
    std::istringstream words(f.extensions);
    for (std::string w; words >> w;) out.push_back(w);
    return out;
}

// The row with the longest extension that ends the file name (case-insensitive).
const PolicyFormatInfo* format_by_extension(const std::string& path) {
    std::string name = std::filesystem::path(path).filename().string();
    for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    const PolicyFormatInfo* best = nullptr;
    std::size_t best_size = 0;
    for (const PolicyFormatInfo& f : policy_formats())
        for (const std::string& e : extensions_of(f))
            if (name.size() > e.size() + 1 && name.ends_with("." + e) && e.size() > best_size) {
                best = &f;
                best_size = e.size();
            }
    return best;
}

const PolicyFormatInfo& format_of(const PolicyFile& file) {
    const PolicyFormatInfo* f = policy_format_named(file.format);
    if (!f) throw Error(file.path, "unknown policy format '" + file.format + "'", "one of " + policy_format_names());
    return *f;
}

}  // namespace

std::string policy_format_names() {
    std::string out;
    for (const PolicyFormatInfo& f : policy_formats()) out += (out.empty() ? "" : "|") + std::string(f.name);
    return out;
}

std::string policy_format_extensions() {
    const auto formats = policy_formats();
    std::string out;
    for (std::size_t i = 0; i < formats.size(); ++i) {
        if (i) out += i + 1 == formats.size() ? " or " : ", ";
        std::string dotted;
        for (const std::string& e : extensions_of(formats[i])) dotted += (dotted.empty() ? "." : "/.") + e;
        out += dotted;
    }
    return out;
}

PolicyFile identify_policy_file(const std::string& path, const std::string& override_format) {
    PolicyFile file;
    file.path = path;
    if (path.starts_with(kExecPrefix)) {
        if (!override_format.empty() && override_format != "exec")
            throw Error("--policy-format", "'" + override_format + "' does not fit an exec: policy", "leave it out");
        file.format = "exec";
        file.sha256 = format_of(file).identity(path);
        return file;
    }
    if (!override_format.empty()) {
        const PolicyFormatInfo* f = policy_format_named(override_format);
        if (!f)
            throw Error(path, "unknown policy format '" + override_format + "'",
                        "use a " + policy_format_extensions() + " file, or --policy-format " + policy_format_names());
        file.format = f->name;
    } else {
        std::string ext = std::filesystem::path(path).extension().string();
        if (!ext.empty()) ext.erase(0, 1);
        const PolicyFormatInfo* f = format_by_extension(path);
        if (!f)
            throw Error(
                path, "unknown policy format '" + ext + "'",
                "use a " + policy_format_extensions() + " file, exec:CMD, or --policy-format " + policy_format_names());
        file.format = f->name;
    }
    std::error_code ec;
    if (!std::filesystem::exists(path, ec))  // as for --spec: say which flag named it
        throw Error(path, "no such file", "check the path given to --policy");
    const PolicyFormatInfo& format = format_of(file);
    file.sha256 = format.identity ? format.identity(path) : files::sha256(path);
    return file;
}

bool is_computed(const PolicyFile& file) { return format_of(file).computed; }

std::vector<ActionId> all_actions(const Spec& spec, const PolicyFile& file, const PolicyOptions& options) {
    if (spec.space.size > options.materialize_threshold)
        throw Error(file.path, "the space has " + std::to_string(spec.space.size) + " states, too many to ask them all",
                    "at most --materialize-threshold states");
    const auto policy = load_policy(spec, file, options);
    return all_actions(spec, *policy);
}

std::vector<ActionId> all_actions(const Spec& spec, Policy& policy) {
    const auto validity = make_state_filter(spec.space, spec.validity);
    std::vector<StateIndex> states;
    for (StateIndex s = 0; s < spec.space.size; ++s)
        if (!validity || validity->valid(s)) states.push_back(s);
    std::vector<ActionId> asked(states.size());
    policy.act(states, asked);
    std::vector<ActionId> actions(spec.space.size, kInvalidState);
    for (std::size_t i = 0; i < states.size(); ++i) actions[states[i]] = asked[i];
    return actions;
}

namespace {

// In a Markov game, the agent whose decisions a policy gives is one of its
// settings, whatever the format, so that every report names it.
class AgentPolicy final : public ForwardingPolicy {
public:
    AgentPolicy(std::unique_ptr<Policy> inner, std::string agent)
        : ForwardingPolicy(std::move(inner)), agent_(std::move(agent)) {}
    std::vector<PolicySetting> settings() const override {
        std::vector<PolicySetting> out = inner().settings();
        out.push_back({"agent", agent_, SettingSource::flag});
        return out;
    }

private:
    std::string agent_;
};

std::unique_ptr<Policy> with_agent(std::unique_ptr<Policy> policy, const Spec& spec, std::optional<std::size_t> agent) {
    if (!agent || spec.agents.empty()) return policy;
    return std::make_unique<AgentPolicy>(std::move(policy), spec.agents[*agent]);
}

// --min-margin: the network loaded for the spec without the pseudo-action,
// answering its clear winners (behind the cache, as any network).
std::unique_ptr<Policy> load_clear_winners(const Spec& spec, const PolicyFile& file, const PolicyOptions& options,
                                           const PolicyFormatInfo& format) {
    if (!format.computed || format.name == std::string("exec"))
        throw Error(file.path, "--min-margin needs the policy's scores, and this " + file.format + " policy gives only actions",
                    "use a network whose action is the argmax of its outputs, or drop --min-margin");
    if (spec.actions.empty() || spec.actions.back() != kNoClearWinner)
        throw Error(file.path, "--min-margin needs the spec with its no-clear-winner action", "load it with with_no_clear_winner");
    auto base = std::make_shared<Spec>(spec);  // the network keeps a reference to it: the wrapper owns it
    base->actions.pop_back();
    return clear_winners_only(base, format.load(*base, file.path, options), *options.min_margin, file.path);
}

}  // namespace

// A network sits behind a cache, so every state costs one evaluation per process.
std::unique_ptr<Policy> load_policy(const Spec& spec, const PolicyFile& file, const PolicyOptions& options) {
    const PolicyFormatInfo& format = format_of(file);
    const auto agent = agent_index(spec, options.agent);  // whose decision: never a default for several agents
    if (spec.agents.size() > 1 && !format.agents)
        throw Error(file.path,
                    "a " + file.format + " table holds one action per state, the spec has " +
                        std::to_string(spec.agents.size()) + " agents",
                    "use a CSV table with one action.<agent> column per agent, a network or a program");
    auto policy = options.min_margin ? load_clear_winners(spec, file, options, format)
                                     : format.load(spec, file.path, options);
    if (!format.computed) return with_agent(std::move(policy), spec, agent);
    auto cached = std::make_unique<CachedPolicy>(std::move(policy), spec.space.size);
    if (materializes(spec.space.size, options, format.name))
        cached->fill_all(options.batch_size, make_state_filter(spec.space, spec.validity).get(), options.progress,
                         options.jobs);
    return with_agent(std::move(cached), spec, agent);
}

}  // namespace rrcf
