#include "rrcf/check.hpp"

#include <sstream>

#include "policy/formats.hpp"
#include "rrcf/error.hpp"

namespace rrcf {

CheckResult check_policy(const Spec& spec, const PolicyFile& file, const PolicyOptions& options) {
    CheckResult result;
    const PolicyFormatInfo* format = policy_format_named(file.format);
    if (format && format->describe) {
        result.network = format->describe(spec, file.path, options);
        const NetworkSummary& n = *result.network;
        if (n.observation.action_from == ActionFrom::argmax && n.output_width &&
            static_cast<std::size_t>(*n.output_width) != spec.actions.size())
            throw Error(file.path,
                        "output '" + n.output + "' has " + std::to_string(*n.output_width) +
                            " values per state, the spec declares " + std::to_string(spec.actions.size()) + " actions",
                        "declare one action per network output");
    }
    if (spec.space.size <= options.materialize_threshold) {
        std::map<ActionId, std::uint64_t> histogram;
        for (ActionId a : all_actions(spec, file, options)) ++histogram[a];  // kInvalidState counts the invalid
        result.histogram = histogram;
    } else {
        load_policy(spec, file, options);  // loads and validates what can be without asking every state
    }
    return result;
}

std::string check_text(const Spec& spec, const PolicyFile& file, const CheckResult& r) {
    std::ostringstream out;
    const Space& sp = spec.space;
    out << "spec " << spec.name << " (" << spec.path << "): " << sp.size << " states, " << sp.factors.size()
        << " factors, " << spec.actions.size() << " actions, distance " << to_string(sp.metric) << "\n";
    out << "  factor      kind         domain\n";
    for (const Factor& f : sp.factors) {
        std::string domain;
        if (f.kind == FactorKind::numeric) {
            domain =
                "[" + std::to_string(f.lo) + ", " + std::to_string(f.lo + static_cast<std::int64_t>(f.size - 1)) + "]";
        } else if (!f.labels.empty()) {
            for (const std::string& l : f.labels) domain += (domain.empty() ? "" : " ") + l;
        } else {
            domain = std::to_string(f.size) + " values";
        }
        if (f.weight != 1) domain += "  weight " + std::to_string(f.weight);
        if (f.frozen) domain += "  frozen";
        std::string name = f.name, kind = to_string(f.kind);
        name.resize(std::max<std::size_t>(name.size(), 11), ' ');
        kind.resize(std::max<std::size_t>(kind.size(), 12), ' ');
        out << "  " << name << " " << kind << " " << domain << "\n";
    }
    out << "policy " << file.path << " (" << file.format << ", sha256 " << file.sha256.substr(0, 12) << ")\n";
    if (r.network) {
        const NetworkSummary& n = *r.network;
        out << "  encoding " << to_string(n.observation.encoding) << ": " << n.encoding_size << " values per state\n";
        out << "  input  " << n.input << " " << n.input_type << " " << n.input_shape << "\n";
        out << "  output " << n.output << " " << n.output_type << " " << n.output_shape << ", action by "
            << to_string(n.observation.action_from) << "\n";
    }
    if (r.histogram) {
        out << "actions over all " << sp.size << " states:\n";
        for (std::size_t a = 0; a < spec.actions.size(); ++a) {
            const auto it = r.histogram->find(static_cast<ActionId>(a));
            out << "  " << spec.actions[a] << " " << (it == r.histogram->end() ? 0 : it->second) << "\n";
        }
        if (const auto it = r.histogram->find(kInvalidState); it != r.histogram->end())
            out << "  (invalid, never asked) " << it->second << "\n";
    } else {
        out << "(more than the materialize threshold of states: no action histogram)\n";
    }
    return out.str();
}

}  // namespace rrcf
