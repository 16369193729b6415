#include "rrcf/spec.hpp"

#include <algorithm>
#include <set>
#include <stdexcept>

#include "rrcf/state.hpp"
#include "spec/identifier.hpp"
#include "spec/observation_yaml.hpp"
#include "spec/render_layout_yaml.hpp"
#include "spec/yaml_util.hpp"
#include "util/files.hpp"

namespace rrcf {

namespace {

std::vector<std::string> read_labels(const yaml::Reader& r, const YAML::Node& node, const std::string& what) {
    r.require_sequence(node, what);
    if (node.size() == 0) r.fail(node, what + " is empty", "a domain needs at least one value");
    std::vector<std::string> labels;
    std::set<std::string> seen;
    for (const YAML::Node& v : node) {
        std::string label = r.string(v, "each of " + what);
        if (!seen.insert(label).second) r.fail(v, "duplicate value '" + label + "' in " + what);
        labels.push_back(std::move(label));
    }
    return labels;
}

// A numeric factor's `range: [lo, hi]`.
void read_range(const yaml::Reader& r, const YAML::Node& node, const std::string& what, Factor& f) {
    r.only_keys(node, {"name", "kind", "range", "weight", "frozen", "description"}, what);
    const YAML::Node range = node["range"];
    if (!range) r.fail(node, what + " has no 'range'", "numeric factors need range: [lo, hi]");
    if (!range.IsSequence() || range.size() != 2) r.fail(range, what + " range must be [lo, hi]");
    const std::int64_t lo = r.integer(range[0], what + " range lo");
    const std::int64_t hi = r.integer(range[1], what + " range hi");
    if (hi < lo)
        r.fail(range, what + " range [" + std::to_string(lo) + ", " + std::to_string(hi) + "] is empty or reversed",
               "write [lo, hi] with lo <= hi");
    f.lo = lo;
    f.size = static_cast<std::uint64_t>(hi) - static_cast<std::uint64_t>(lo) + 1;  // no signed overflow
    if (f.size == 0) r.fail(range, what + " range is too large");
}

// A categorical or cyclic factor's `values:` (or `labels:`) and/or `size:`.
void read_values(const yaml::Reader& r, const YAML::Node& node, const std::string& what, Factor& f) {
    r.only_keys(node, {"name", "kind", "values", "labels", "size", "weight", "frozen", "description"}, what);
    if (node["values"] && node["labels"])
        r.fail(node["labels"], what + " has both 'values' and 'labels'", "they mean the same; keep one");
    const YAML::Node labels = node["values"] ? node["values"] : node["labels"];
    if (labels) f.labels = read_labels(r, labels, what + " values");
    if (node["size"]) {
        f.size = r.positive(node["size"], what + " size");
        if (!f.labels.empty() && f.labels.size() != f.size)
            r.fail(node["size"], what + " size " + std::to_string(f.size) + " differs from its " +
                                     std::to_string(f.labels.size()) + " values");
    } else if (!f.labels.empty()) {
        f.size = f.labels.size();
    } else {
        r.fail(node, what + " needs 'values' or 'size'");
    }
}

Factor read_factor(const yaml::Reader& r, const YAML::Node& node, std::size_t index) {
    const std::string where = "factor #" + std::to_string(index + 1);
    r.require_map(node, where);
    if (!node["name"]) r.fail(node, where + " has no 'name'");
    Factor f;
    f.name = r.string(node["name"], where + " name");
    if (!is_identifier(f.name))
        r.fail(node["name"], "factor name '" + f.name + "' is not an identifier",
               "use letters, digits and _, not starting with a digit");
    const std::string what = "factor '" + f.name + "'";
    if (!node["kind"]) r.fail(node, what + " has no 'kind'", name_choices<FactorKind>());
    f.kind = r.named<FactorKind>(node["kind"], what + " kind", " for " + what);
    if (f.kind == FactorKind::numeric)
        read_range(r, node, what, f);
    else
        read_values(r, node, what, f);
    if (node["weight"]) {
        f.weight = r.positive(node["weight"], what + " weight");
        if (f.weight > (1u << 20)) r.fail(node["weight"], what + " weight is too large", "at most 1048576");
    }
    if (node["frozen"]) f.frozen = r.boolean(node["frozen"], what + " frozen");
    return f;
}

[[noreturn]] void unknown_factor(const yaml::Reader& r, const YAML::Node& at, const std::string& name,
                                 const Space& space) {
    std::vector<std::string> names;
    std::string all;
    for (const Factor& f : space.factors) names.push_back(f.name), all += (all.empty() ? "" : ", ") + f.name;
    r.fail(at, "unknown factor '" + name + "' in forbid", did_you_mean(name, names) + "factors: " + all);
}

// `constraints:` (expressions, checked here) and `forbid:` (partial assignments).
Validity read_validity(const yaml::Reader& r, const YAML::Node& root, const Space& space) {
    Validity v;
    if (const YAML::Node list = root["constraints"]) {
        r.require_sequence(list, "constraints");
        for (const YAML::Node& c : list) {
            if (!c.Tag().empty() && c.Tag() != "?" && c.Tag() != "!")
                r.fail(c, "a constraint starting with '!' reads as a YAML tag (" + c.Tag() + ")",
                       "quote it: - \"!(x == 1)\"");
            v.constraints.push_back({r.string(c, "each constraint"), yaml::line_of(c)});
        }
        check_constraints(space, v, r.source);
    }
    if (const YAML::Node list = root["forbid"]) {
        r.require_sequence(list, "forbid");
        for (const YAML::Node& item : list) {
            r.require_map(item, "each forbid entry");
            if (item.size() == 0) r.fail(item, "an empty forbid entry would forbid every state", "e.g. {x: 2, y: 1}");
            ForbiddenAssignment f;
            f.line = yaml::line_of(item);
            for (const auto& kv : item) {
                const std::string name = r.string(kv.first, "a forbid factor");
                std::size_t j = 0;
                while (j < space.factors.size() && space.factors[j].name != name) ++j;
                if (j == space.factors.size()) unknown_factor(r, kv.first, name, space);
                const std::string value = r.string(kv.second, "forbid value of '" + name + "'");
                f.positions.emplace_back(j, parse_value(space.factors[j], value, r.source, yaml::line_of(kv.second)));
                f.text += (f.text.empty() ? "{" : ", ") + name + ": " + value;
            }
            f.text += "}";
            v.forbid.push_back(std::move(f));
        }
    }
    return v;
}

// Markov games: the agents whose decisions the policy gives (one name each).
std::vector<std::string> read_agents(const yaml::Reader& r, const YAML::Node& node) {
    r.require_sequence(node, "agents");
    if (node.size() == 0) r.fail(node, "agents is empty", "leave it out for a single agent");
    std::vector<std::string> agents;
    for (const YAML::Node& a : node) {
        std::string name = r.string(a, "each agent");
        if (name.empty() || name.find_first_of(",=\"\n\r\t ") != std::string::npos)
            r.fail(a, "agent name '" + name + "' is empty or holds a space, comma, '=' or quote");
        if (std::find(agents.begin(), agents.end(), name) != agents.end()) r.fail(a, "duplicate agent '" + name + "'");
        agents.push_back(std::move(name));
    }
    return agents;
}

}  // namespace

Spec parse_spec(const std::string& text, const std::string& source) {
    const yaml::Reader r{source};
    const YAML::Node root = yaml::parse(text, source);
    if (!root || root.IsNull()) throw Error(source, "the spec is empty", "see docs/spec-format.md");
    r.require_map(root, "the spec");
    r.only_keys(root,
                {"name", "description", "factors", "actions", "agents", "distance", "constraints", "forbid",
                 "observation", "render"},
                "the spec");

    Spec spec;
    spec.path = source;
    if (!root["name"]) r.fail(root, "the spec has no 'name'");
    spec.name = r.string(root["name"], "name");

    const YAML::Node factors = root["factors"];
    if (!factors) r.fail(root, "the spec has no 'factors'");
    r.require_sequence(factors, "factors");
    if (factors.size() == 0) r.fail(factors, "factors is empty", "declare at least one factor");
    if (factors.size() > kMaxFactors)
        r.fail(factors, "declares " + std::to_string(factors.size()) + " factors, more than rrcf takes",
               "at most " + std::to_string(kMaxFactors) + "; freeze or drop the factors that cannot change");
    std::vector<Factor> list;
    std::set<std::string> names;
    for (std::size_t i = 0; i < factors.size(); ++i) {
        list.push_back(read_factor(r, factors[i], i));
        if (!names.insert(list.back().name).second)
            r.fail(factors[i]["name"], "duplicate factor name '" + list.back().name + "'");
    }

    const YAML::Node actions = root["actions"];
    if (!actions) r.fail(root, "the spec has no 'actions'");
    r.require_sequence(actions, "actions");
    if (actions.size() == 0) r.fail(actions, "actions is empty", "declare at least one action");
    if (actions.size() > kMaxActions)
        r.fail(actions, "declares " + std::to_string(actions.size()) + " actions, more than rrcf takes",
               "at most " + std::to_string(kMaxActions));
    std::set<std::string> seen;
    for (const YAML::Node& a : actions) {
        std::string label = r.string(a, "each action");
        if (!seen.insert(label).second) r.fail(a, "duplicate action '" + label + "'");
        spec.actions.push_back(std::move(label));
    }

    if (root["agents"]) spec.agents = read_agents(r, root["agents"]);

    const Metric metric = root["distance"] ? r.named<Metric>(root["distance"], "distance") : Metric::hybrid;
    try {
        spec.space = make_space(std::move(list), metric);
    } catch (const std::invalid_argument& e) {
        r.fail(factors, e.what(), "use fewer or smaller factors");
    }
    if (root["constraints"] || root["forbid"]) spec.validity = read_validity(r, root, spec.space);
    if (root["observation"]) spec.observation = read_observation(r, root["observation"], spec.space, "observation");
    if (root["render"]) spec.render = read_render(r, root["render"], spec.space, spec.actions);
    return spec;
}

Spec load_spec(const std::string& path) {
    return parse_spec(files::read(path, "check the path given to --spec"), path);
}

ActionId action_id(const Spec& spec, std::string_view token, const std::string& source) {
    for (std::size_t a = 0; a < spec.actions.size(); ++a)
        if (spec.actions[a] == token) return static_cast<ActionId>(a);
    std::int64_t v = 0;
    if (yaml::parse_int(token, v) && v >= 0 && v < static_cast<std::int64_t>(spec.actions.size()))
        return static_cast<ActionId>(v);
    std::string list;
    for (const std::string& a : spec.actions) list += (list.empty() ? "" : ", ") + a;
    throw Error(source, "unknown action '" + std::string(token) + "'",
                did_you_mean(token, spec.actions) + "one of " + list + " or an index 0.." +
                    std::to_string(spec.actions.size() - 1));
}

std::optional<std::size_t> agent_index(const Spec& spec, const std::string& text) {
    std::string list;
    for (const std::string& a : spec.agents) list += (list.empty() ? "" : ", ") + a;
    if (text.empty()) {
        if (spec.agents.size() <= 1) return spec.agents.empty() ? std::nullopt : std::optional<std::size_t>(0);
        throw Error("--agent",
                    "the spec declares " + std::to_string(spec.agents.size()) + " agents; say whose decision",
                    "--agent NAME, one of " + list);
    }
    if (spec.agents.empty())
        throw Error("--agent", "the spec declares no agents", "declare agents: [a, b] in the spec, or drop --agent");
    for (std::size_t i = 0; i < spec.agents.size(); ++i)
        if (spec.agents[i] == text) return i;
    std::int64_t v = 0;
    if (yaml::parse_int(text, v) && v >= 0 && v < static_cast<std::int64_t>(spec.agents.size()))
        return static_cast<std::size_t>(v);
    throw Error("--agent", "unknown agent '" + text + "'",
                did_you_mean(text, spec.agents) + "one of " + list + " or an index 0.." +
                    std::to_string(spec.agents.size() - 1));
}

}  // namespace rrcf
