#include "rrcf/check.hpp"

#include <sstream>

#include "policy/formats.hpp"
#include "rrcf/error.hpp"
#include "util/utf8.hpp"

namespace rrcf {

namespace {

// Columns are counted in characters, not bytes: a label may be UTF-8.
std::size_t characters(const std::string& text) {
    std::size_t n = 0;
    for (char c : text) n += (static_cast<unsigned char>(c) & 0xC0) != 0x80;
    return n;
}

std::string padded(std::string text, std::size_t width) {
    const std::size_t n = characters(text);
    if (n < width) text.append(width - n, ' ');
    return text;
}

// Every valid state's action counted, a million states at a time (a table
// past the materialize threshold is never held as one array of actions).
std::map<ActionId, std::uint64_t> action_histogram(const Spec& spec, Policy& policy) {
    constexpr StateIndex kChunk = 1 << 20;
    const auto validity = make_state_filter(spec.space, spec.validity);
    std::map<ActionId, std::uint64_t> histogram;
    std::vector<StateIndex> states;
    std::vector<ActionId> actions;
    for (StateIndex start = 0; start < spec.space.size; start += kChunk) {
        states.clear();
        const StateIndex end = std::min(spec.space.size, start + kChunk);
        for (StateIndex s = start; s < end; ++s)
            if (!validity || validity->valid(s)) states.push_back(s);
        histogram[kInvalidState] += (end - start) - states.size();
        actions.resize(states.size());
        policy.act(states, actions);
        for (ActionId a : actions) ++histogram[a];
    }
    if (histogram[kInvalidState] == 0) histogram.erase(kInvalidState);
    return histogram;
}

std::string domain_text(const Factor& f) {
    std::string domain;
    if (f.kind == FactorKind::numeric) {
        domain = "[" + std::to_string(f.lo) + ", " + std::to_string(f.lo + static_cast<std::int64_t>(f.size - 1)) + "]";
    } else if (!f.labels.empty()) {
        for (const std::string& l : f.labels) domain += (domain.empty() ? "" : " ") + l;
    } else {
        domain = std::to_string(f.size) + " values";
    }
    if (f.weight != 1) domain += "  weight " + std::to_string(f.weight);
    if (f.frozen) domain += "  frozen";
    return domain;
}

void histogram_text(std::ostream& out, const Spec& spec, const std::map<ActionId, std::uint64_t>& histogram) {
    out << "actions over all " << spec.space.size << " states:\n";
    std::size_t width = 0;
    for (const std::string& a : spec.actions) width = std::max(width, characters(a));
    for (std::size_t a = 0; a < spec.actions.size(); ++a) {
        const auto it = histogram.find(static_cast<ActionId>(a));
        out << "  " << padded(spec.actions[a], width) << " " << (it == histogram.end() ? 0 : it->second) << "\n";
    }
    if (const auto it = histogram.find(kInvalidState); it != histogram.end())
        out << "  (invalid, never asked) " << it->second << "\n";
}

}  // namespace

SpecCheck check_spec(const Spec& spec) {
    SpecCheck c;
    const auto validity = make_state_filter(spec.space, spec.validity);
    if (!validity) {
        c.valid_states = spec.space.size;
    } else if (spec.space.size <= kCountValidLimit) {
        StateIndex n = 0;
        for (StateIndex s = 0; s < spec.space.size; ++s) n += validity->valid(s);
        c.valid_states = n;
    }
    return c;
}

std::string check_spec_text(const Spec& spec, const SpecCheck& check) {
    std::ostringstream out;
    const Space& sp = spec.space;
    out << "spec " << spec.name << " (" << spec.path << "): " << sp.size << " states, " << sp.factors.size()
        << " factors, " << spec.actions.size() << " actions, distance " << to_string(sp.metric) << "\n";
    std::size_t name_width = 6, kind_width = 4;
    for (const Factor& f : sp.factors) {
        name_width = std::max(name_width, characters(f.name));
        kind_width = std::max(kind_width, std::string(to_string(f.kind)).size());
    }
    out << "  " << padded("factor", name_width) << "  " << padded("kind", kind_width) << "  domain\n";
    for (const Factor& f : sp.factors)
        out << "  " << padded(f.name, name_width) << "  " << padded(std::string(to_string(f.kind)), kind_width) << "  "
            << domain_text(f) << "\n";
    std::string actions;
    for (const std::string& a : spec.actions) actions += (actions.empty() ? "" : " ") + a;
    out << "  actions: " << actions << "\n";
    if (!spec.agents.empty()) {
        std::string agents;
        for (const std::string& a : spec.agents) agents += (agents.empty() ? "" : " ") + a;
        out << "  agents: " << agents << " (--agent picks whose decision)\n";
    }
    for (const Constraint& c : spec.validity.constraints)
        out << "  constraint (line " << c.line << "): " << c.expression << "\n";
    for (const ForbiddenAssignment& f : spec.validity.forbid)
        out << "  forbid (line " << f.line << "): " << f.text << "\n";
    if (check.valid_states)
        out << "  valid states: " << *check.valid_states << " of " << sp.size << "\n";
    else
        out << "  valid states: not counted (more than " << kCountValidLimit << " states)\n";
    return utf8::printable(out.str(), "\n");  // names and labels from the spec: no terminal escapes
}

CheckResult check_policy(const Spec& spec, const PolicyFile& file, const PolicyOptions& options) {
    CheckResult result;
    result.spec = check_spec(spec);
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
    const auto policy = load_policy(spec, file, options);  // loads and validates what can be without asking
    result.settings = policy->settings();
    // A table answers from memory: counted at any size. A network or a program
    // is asked every state only up to the materialize threshold.
    if (!(format && format->computed) || spec.space.size <= options.materialize_threshold)
        result.histogram = action_histogram(spec, *policy);
    return result;
}

std::string check_text(const Spec& spec, const PolicyFile& file, const CheckResult& r) {
    std::ostringstream out;
    out << check_spec_text(spec, r.spec);
    out << "policy " << file.path << " (" << file.format << ", sha256 " << file.sha256.substr(0, 12) << ")\n";
    if (r.network) {
        const NetworkSummary& n = *r.network;
        out << "  encoding " << to_string(n.observation.encoding) << ": " << n.encoding_size << " values per state\n";
        out << "  input  " << n.input << " " << n.input_type << " " << n.input_shape << "\n";
        out << "  output " << n.output << " " << n.output_type << " " << n.output_shape << ", action by "
            << to_string(n.observation.action_from) << "\n";
        out << "  backend " << n.backend << (n.backend_note.empty() ? "" : " (not native: " + n.backend_note + ")")
            << "\n";
    }
    if (!r.settings.empty()) {
        std::size_t key_width = 0, source_width = 0;  // the value last: a long one breaks no column
        for (const PolicySetting& s : r.settings) {
            key_width = std::max(key_width, characters(s.key));
            source_width = std::max(source_width, characters(to_string(s.source)) + 2);
        }
        out << "  settings (from spec, side-car, flag, file, program or default):\n";
        for (const PolicySetting& s : r.settings)
            out << "    " << padded(s.key, key_width) << "  "
                << padded("(" + std::string(to_string(s.source)) + ")", source_width) << "  " << s.value << "\n";
    }
    if (r.histogram)
        histogram_text(out, spec, *r.histogram);
    else
        out << "actions: not counted (a network or program is asked every state only up to "
               "--materialize-threshold; raise it to count them)\n";
    return utf8::printable(out.str(), "\n");
}

}  // namespace rrcf
