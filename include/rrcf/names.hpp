#pragma once
// One name table per enum: the names rrcf prints in reports, parses from flags
// and files, and lists in errors and help, all read from the same rows.
//
// Beside each enum E its header defines `constexpr NameTable<E> names_of(E)`
// (found by argument-dependent lookup). The first row of a value is its name;
// a later row with the same value is an alias, accepted but never printed.
#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace rrcf {

template <class E>
struct Named {
    E value;
    const char* name;
};

template <class E>
struct NameTable {
    const char* noun;  // what a value is called in errors: "mode", "format"
    std::span<const Named<E>> rows;
};

template <class E>
concept NamedEnum = requires(E e) {
    {names_of(e).rows};
};

template <NamedEnum E>
constexpr const char* to_string(E e) {
    for (const Named<E>& n : names_of(E{}).rows)
        if (n.value == e) return n.name;
    return "?";
}

// nullopt when `text` is no name (or alias) of the table.
template <NamedEnum E>
constexpr std::optional<E> from_name(std::string_view text) {
    for (const Named<E>& n : names_of(E{}).rows)
        if (text == n.name) return n.value;
    return std::nullopt;
}

// "exact, cutoff or radius": every name, aliases included, for hints and help.
template <NamedEnum E>
std::string name_choices() {
    const auto rows = names_of(E{}).rows;
    std::string out;
    for (std::size_t i = 0; i < rows.size(); ++i) {
        if (i) out += i + 1 == rows.size() ? " or " : ", ";
        out += rows[i].name;
    }
    return out;
}

// Every name, aliases included, for suggestions.
template <NamedEnum E>
std::vector<std::string> all_names() {
    std::vector<std::string> out;
    for (const Named<E>& n : names_of(E{}).rows) out.emplace_back(n.name);
    return out;
}

// "exact|cutoff|radius", for usage lines.
template <NamedEnum E>
std::string name_bars() {
    std::string out;
    for (const Named<E>& n : names_of(E{}).rows) out += (out.empty() ? "" : "|") + std::string(n.name);
    return out;
}

}  // namespace rrcf
