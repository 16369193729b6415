// YAML or JSON index maps: {state index: action}, one entry per state.
#include "policy/table.hpp"
#include "rrcf/error.hpp"
#include "rrcf/policy_file.hpp"
#include "spec/yaml_util.hpp"
#include "util/files.hpp"

namespace rrcf {

std::unique_ptr<Policy> load_index_map_policy(const Spec& spec, const std::string& path, const PolicyOptions&) {
    check_action_count(spec, path);
    const std::string text = files::read(path, "check the path given to --policy");
    const yaml::Reader r{path};
    const YAML::Node root = yaml::parse(text, path);
    if (!root.IsMap() || root.size() == 0)
        throw Error(path, yaml::line_of(root), "expected a mapping of state index to action index",
                    "e.g. {\"0\": 2, \"1\": 4}");
    auto table = std::make_unique<TablePolicy>(spec, path);
    for (const auto& kv : root) {
        const std::int64_t s = r.integer(kv.first, "a state index key");
        if (s < 0 || static_cast<std::uint64_t>(s) >= spec.space.size)
            r.fail(kv.first, "state index " + std::to_string(s) + " is outside the space",
                   "indices run 0.." + std::to_string(spec.space.size - 1));
        if (!kv.second.IsScalar()) r.fail(kv.second, "the action of state " + std::to_string(s) + " must be a scalar");
        const int line = yaml::line_of(kv.second);
        const ActionId a = action_id(spec, kv.second.Scalar(), path + ":" + std::to_string(line));
        if (int earlier = table->set(static_cast<StateIndex>(s), a, line))
            r.fail(kv.first, "state index " + std::to_string(s) + " appears twice",
                   "first at line " + std::to_string(earlier));
    }
    table->done_loading();
    return table;
}

}  // namespace rrcf
