#include "rrcf/policy_file.hpp"

#include <filesystem>

#include "file_util.hpp"
#include "rrcf/error.hpp"
#include "onnx_policy.hpp"
#include "rrcf/cached_policy.hpp"
#include "table_policy.hpp"

namespace rrcf {

const char* to_string(PolicyFormat format) {
    switch (format) {
        case PolicyFormat::csv: return "csv";
        case PolicyFormat::yaml: return "yaml";
        case PolicyFormat::json: return "json";
        case PolicyFormat::npy: return "npy";
        case PolicyFormat::onnx: return "onnx";
    }
    return "?";
}

PolicyFile identify_policy_file(const std::string& path, const std::string& override_format) {
    std::string name = override_format;
    if (name.empty()) {
        name = std::filesystem::path(path).extension().string();
        if (!name.empty()) name.erase(0, 1);
        for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    }
    PolicyFile file;
    file.path = path;
    if (name == "csv") file.format = PolicyFormat::csv;
    else if (name == "yaml" || name == "yml") file.format = PolicyFormat::yaml;
    else if (name == "json") file.format = PolicyFormat::json;
    else if (name == "npy") file.format = PolicyFormat::npy;
    else if (name == "onnx") file.format = PolicyFormat::onnx;
    else
        throw Error(path, "unknown policy format '" + name + "'",
                    "use a .csv, .yaml, .json or .npy file, or --policy-format");
    file.sha256 = files::sha256(path);
    return file;
}

std::string sidecar_path(const std::string& policy_path) { return policy_path + ".yaml"; }

bool materializes(const Spec& spec, const PolicyOptions& options) {
    return options.materialize == Materialize::always ||
           (options.materialize == Materialize::automatic && spec.space.size <= options.materialize_threshold);
}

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

std::unique_ptr<Policy> load_policy(const Spec& spec, const PolicyFile& file, const PolicyOptions& options) {
    switch (file.format) {
        case PolicyFormat::csv: return load_csv_policy(spec, file.path);
        case PolicyFormat::yaml:
        case PolicyFormat::json: return load_index_map_policy(spec, file.path);
        case PolicyFormat::npy: return load_npy_policy(spec, file.path);
        case PolicyFormat::onnx: break;
    }
    auto cached = std::make_unique<CachedPolicy>(load_onnx_policy(spec, file.path, options), spec.space.size);
    if (materializes(spec, options)) cached->fill_all(options.batch_size, make_state_filter(spec.space, spec.validity).get());
    return cached;
}

}  // namespace rrcf
