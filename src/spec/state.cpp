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
    throw Error(source, line, "'" + std::string(token) + "' is not a value of factor '" + f.name + "'", domain_hint(f));
}

StateIndex parse_state(const Space& space, std::string_view text, const std::string& source, int line) {
    text = trim(text);
    if (text.size() >= 2 &&
        ((text.front() == '(' && text.back() == ')') || (text.front() == '[' && text.back() == ']')))
        text = trim(text.substr(1, text.size() - 2));
    const std::size_t k = space.factors.size();
    std::string names;
    for (const Factor& f : space.factors) names += (names.empty() ? "" : ",") + f.name;
    if (text.empty()) throw Error(source, line, "empty state", "give " + std::to_string(k) + " values: " + names);

    const std::vector<std::string_view> tokens = split(text, ',');
    const bool named = text.find('=') != std::string_view::npos;
    Positions pos(k);
    if (!named) {
        if (tokens.size() != k)
            throw Error(source, line,
                        "state has " + std::to_string(tokens.size()) + " values, the spec has " + std::to_string(k) +
                            " factors",
                        "give values for " + names);
        for (std::size_t j = 0; j < k; ++j) pos[j] = parse_value(space.factors[j], tokens[j], source, line);
        return state_index(space, pos);
    }
    std::vector<bool> given(k, false);
    for (std::string_view token : tokens) {
        const std::size_t eq = token.find('=');
        if (eq == std::string_view::npos)
            throw Error(source, line, "'" + std::string(token) + "' is not of the form name=value",
                        "write every factor as name=value, or none");
        const std::string_view name = trim(token.substr(0, eq));
        const std::string_view value = trim(token.substr(eq + 1));
        std::size_t j = 0;
        while (j < k && space.factors[j].name != name) ++j;
        if (j == k) throw Error(source, line, "unknown factor '" + std::string(name) + "'", "factors: " + names);
        if (given[j]) throw Error(source, line, "factor '" + std::string(name) + "' is given twice");
        given[j] = true;
        pos[j] = parse_value(space.factors[j], value, source, line);
    }
    for (std::size_t j = 0; j < k; ++j)
        if (!given[j])
            throw Error(source, line, "factor '" + space.factors[j].name + "' is missing from the state",
                        "give every factor: " + names);
    return state_index(space, pos);
}

}  // namespace rrcf
