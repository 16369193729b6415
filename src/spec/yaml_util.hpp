#pragma once
// Strict reading of YAML values with file:line errors (private to src/).
#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <initializer_list>
#include <string>

#include "rrcf/error.hpp"
#include "rrcf/names.hpp"
#include "rrcf/spelling.hpp"

namespace rrcf::yaml {

int line_of(const YAML::Node& node);  // 1-based, 0 when unknown

// Parses text; a syntax error becomes rrcf::Error with its line.
YAML::Node parse(const std::string& text, const std::string& source);

struct Reader {
    std::string source;

    [[noreturn]] void fail(const YAML::Node& at, const std::string& what, const std::string& hint = {}) const;
    // Every key of the map must be one of `allowed`; `where` names the map in errors.
    void only_keys(const YAML::Node& map, std::initializer_list<const char*> allowed, const std::string& where) const;
    const YAML::Node& require_map(const YAML::Node& node, const std::string& what) const;
    const YAML::Node& require_sequence(const YAML::Node& node, const std::string& what) const;
    std::string string(const YAML::Node& node, const std::string& what) const;
    std::int64_t integer(const YAML::Node& node, const std::string& what) const;
    std::uint64_t positive(const YAML::Node& node, const std::string& what) const;
    bool boolean(const YAML::Node& node, const std::string& what) const;
    // A name of E's table; "unknown <noun> 'x'<context>" with the choices otherwise.
    template <NamedEnum E>
    E named(const YAML::Node& node, const std::string& what, const std::string& context = {}) const {
        const std::string text = string(node, what);
        if (const auto e = from_name<E>(text)) return *e;
        fail(node, std::string("unknown ") + names_of(E{}).noun + " '" + text + "'" + context,
             did_you_mean(text, all_names<E>()) + name_choices<E>());
    }
};

// Strict integer parsing of a whole token (no spaces, no trailing garbage).
bool parse_int(std::string_view text, std::int64_t& out);

}  // namespace rrcf::yaml
