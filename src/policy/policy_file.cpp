#include "rrcf/policy_file.hpp"

#include <filesystem>
#include <sstream>

#include "policy/formats.hpp"
#include "rrcf/cached_policy.hpp"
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

// The row whose extensions include `ext` (lower case, without the dot).
const PolicyFormatInfo* format_by_extension(const std::string& ext) {
    for (const PolicyFormatInfo& f : policy_formats())
        for (const std::string& e : extensions_of(f))
            if (e == ext) return &f;
    return nullptr;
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
    if (!override_format.empty()) {
        const PolicyFormatInfo* f = policy_format_named(override_format);
        if (!f)
            throw Error(path, "unknown policy format '" + override_format + "'",
                        "use a " + policy_format_extensions() + " file, or --policy-format " + policy_format_names());
        file.format = f->name;
    } else {
        std::string ext = std::filesystem::path(path).extension().string();
        if (!ext.empty()) ext.erase(0, 1);
        for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        const PolicyFormatInfo* f = format_by_extension(ext);
        if (!f)
            throw Error(path, "unknown policy format '" + ext + "'",
                        "use a " + policy_format_extensions() + " file, or --policy-format " + policy_format_names());
        file.format = f->name;
    }
    file.sha256 = files::sha256(path);
    return file;
}

bool is_network(const PolicyFile& file) { return format_of(file).network; }

std::vector<ActionId> all_actions(const Spec& spec, const PolicyFile& file, const PolicyOptions& options) {
    if (spec.space.size > options.materialize_threshold)
        throw Error(file.path, "the space has " + std::to_string(spec.space.size) + " states, too many to ask them all",
                    "at most --materialize-threshold states");
    const auto policy = load_policy(spec, file, options);
    const auto validity = make_state_filter(spec.space, spec.validity);
    std::vector<StateIndex> states;
    for (StateIndex s = 0; s < spec.space.size; ++s)
        if (!validity || validity->valid(s)) states.push_back(s);
    std::vector<ActionId> asked(states.size());
    policy->act(states, asked);
    std::vector<ActionId> actions(spec.space.size, kInvalidState);
    for (std::size_t i = 0; i < states.size(); ++i) actions[states[i]] = asked[i];
    return actions;
}

// A network sits behind a cache, so every state costs one evaluation per process.
std::unique_ptr<Policy> load_policy(const Spec& spec, const PolicyFile& file, const PolicyOptions& options) {
    const PolicyFormatInfo& format = format_of(file);
    auto policy = format.load(spec, file.path, options);
    if (!format.network) return policy;
    auto cached = std::make_unique<CachedPolicy>(std::move(policy), spec.space.size);
    if (materializes(spec.space.size, options))
        cached->fill_all(options.batch_size, make_state_filter(spec.space, spec.validity).get());
    return cached;
}

}  // namespace rrcf
