#include "rrcf/state.hpp"

#include <vector>

#include "rrcf/error.hpp"
#include "spec/yaml_util.hpp"

namespace rrcf {

namespace {

std::string_view trim(std::string_view s) {
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
    return s;
}

std::vector<std::string_view> split(std::string_view s, char sep) {
    std::vector<std::string_view> parts;
    std::size_t start = 0;
    for (std::size_t i = 0; i <= s.size(); ++i)
        if (i == s.size() || s[i] == sep) {
            parts.push_back(trim(s.substr(start, i - start)));
            start = i + 1;
        }
    return parts;
}

std::string domain_hint(const Factor& f) {
    if (!f.labels.empty()) {
        std::string list;
        for (const std::string& l : f.labels) list += (list.empty() ? "" : ", ") + l;
        return "one of " + list + " or a position 0.." + std::to_string(f.size - 1);
    }
    if (f.kind == FactorKind::numeric)
        return "an integer in [" + std::to_string(f.lo) + ", " +
               std::to_string(f.lo + static_cast<std::int64_t>(f.size - 1)) + "]";
    return "an integer in [0, " + std::to_string(f.size - 1) + "]";
}

}  // namespace

std::uint64_t parse_value(const Factor& f, std::string_view token, const std::string& source, int line) {
    for (std::size_t p = 0; p < f.labels.size(); ++p)
        if (f.labels[p] == token) return p;
    std::int64_t v = 0;
    if (yaml::parse_int(token, v)) {
        if (f.kind == FactorKind::numeric) {
            // v - lo in unsigned arithmetic: it cannot overflow once v >= lo.
            const std::uint64_t p = static_cast<std::uint64_t>(v) - static_cast<std::uint64_t>(f.lo);
            if (v >= f.lo && p < f.size) return p;
        } else if (v >= 0 && static_cast<std::uint64_t>(v) < f.size) {
            return static_cast<std::uint64_t>(v);
        }
        throw Error(source, line, "value " + std::string(token) + " is out of domain for factor '" + f.name + "'",
                    domain_hint(f));
    }
    throw Error(source, line, "'" + std::string(token) + "' is not a value of factor '" + f.name + "'",
                did_you_mean(token, f.labels) + domain_hint(f));
}

namespace {
std::vector<std::string> names_of_factors(const Space& space) {
    std::vector<std::string> names;
    for (const Factor& f : space.factors) names.push_back(f.name);
    return names;
}

std::string factor_names(const Space& space) {
    std::string names;
    for (const Factor& f : space.factors) names += (names.empty() ? "" : ",") + f.name;
    return names;
}

// "e.g. 0,0,R,R or x=0,y=0,P=R,D=R": the two spellings, with this spec's factors.
std::string syntax_example(const Space& space) {
    std::string values, named;
    for (const Factor& f : space.factors) {
        const std::string v = value_text(f, 0);
        values += (values.empty() ? "" : ",") + v;
        named += (named.empty() ? "" : ",") + f.name + "=" + v;
    }
    return "e.g. " + values + " or " + named;
}

// What a state written the wrong way most likely meant.
std::string syntax_hint(const Space& space, std::string_view text) {
    if (text.find(':') != std::string_view::npos) return "write name=value, not name:value; " + syntax_example(space);
    if (text.back() == ',' || text.front() == ',' || text.find(",,") != std::string_view::npos)
        return "an empty value: a comma too many? " + syntax_example(space);
    if (text.find_first_of(" \t;") != std::string_view::npos)
        return "separate the values with commas; " + syntax_example(space);
    return "give values for " + factor_names(space) + "; " + syntax_example(space);
}
}  // namespace

StateIndex parse_state(const Space& space, std::string_view text, const std::string& source, int line) {
    text = trim(text);
    if (text.size() >= 2 &&
        ((text.front() == '(' && text.back() == ')') || (text.front() == '[' && text.back() == ']')))
        text = trim(text.substr(1, text.size() - 2));
    if (text.empty())
        throw Error(source, line, "empty state",
                    "give " + std::to_string(space.factors.size()) + " values: " + factor_names(space));

    const std::vector<std::string_view> tokens = split(text, ',');
    if (text.find('=') == std::string_view::npos) {
        if (tokens.size() != space.factors.size())
            throw Error(source, line,
                        "state has " + std::to_string(tokens.size()) + (tokens.size() == 1 ? " value" : " values") +
                            ", the spec has " + std::to_string(space.factors.size()) + " factors",
                        syntax_hint(space, text));
        return state_from_values(space, tokens, source, line);
    }
    std::vector<std::pair<std::string_view, std::string_view>> named;
    for (std::string_view token : tokens) {
        const std::size_t eq = token.find('=');
        if (eq == std::string_view::npos)
            throw Error(source, line, "'" + std::string(token) + "' is not of the form name=value",
                        "write every factor as name=value, or none; " + syntax_example(space));
        named.emplace_back(trim(token.substr(0, eq)), trim(token.substr(eq + 1)));
    }
    return state_from_named(space, named, source, line);
}

StateIndex state_from_values(const Space& space, std::span<const std::string_view> values, const std::string& source,
                             int line) {
    const std::size_t k = space.factors.size();
    if (values.size() != k)
        throw Error(
            source, line,
            "state has " + std::to_string(values.size()) + " values, the spec has " + std::to_string(k) + " factors",
            "give values for " + factor_names(space));
    Positions pos(k);
    for (std::size_t j = 0; j < k; ++j) pos[j] = parse_value(space.factors[j], values[j], source, line);
    return state_index(space, pos);
}

StateIndex state_from_named(const Space& space, std::span<const std::pair<std::string_view, std::string_view>> named,
                            const std::string& source, int line) {
    const std::size_t k = space.factors.size();
    Positions pos(k);
    std::vector<bool> given(k, false);
    for (const auto& [name, value] : named) {
        std::size_t j = 0;
        while (j < k && space.factors[j].name != name) ++j;
        if (j == k)
            throw Error(source, line, "unknown factor '" + std::string(name) + "'",
                        did_you_mean(name, names_of_factors(space)) + "factors: " + factor_names(space));
        if (given[j]) throw Error(source, line, "factor '" + std::string(name) + "' is given twice");
        given[j] = true;
        pos[j] = parse_value(space.factors[j], value, source, line);
    }
    for (std::size_t j = 0; j < k; ++j)
        if (!given[j])
            throw Error(source, line, "factor '" + space.factors[j].name + "' is missing from the state",
                        "give every factor: " + factor_names(space));
    return state_index(space, pos);
}

}  // namespace rrcf
