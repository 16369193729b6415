#pragma once
// Strict reading of JSON documents rrcf wrote (private to src/): every value is
// read through a Field that knows where it is ("counterfactuals.minimal[2].action"),
// so a missing key, a wrong type or a value out of range is one clear
// rrcf::Error naming the file and the place, never a crash or a silent default.
#include <nlohmann/json.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "rrcf/names.hpp"

namespace rrcf {

using Json = nlohmann::ordered_json;

// An optional value as JSON: the value, or null.
template <class T>
Json optional_json(const std::optional<T>& v) {
    return v ? Json(*v) : Json(nullptr);
}

// The document a Field belongs to: `source` names the file in errors, `hint`
// ends every error from it. It must outlive the Fields read from it.
struct JsonDocument {
    std::string source, hint;
};

class Field {
public:
    Field(const Json& value, std::string where, const JsonDocument& doc);

    // Parses text as the document's root; throws rrcf::Error for anything but one JSON value.
    static Json parse(const std::string& text, const std::string& source, const std::string& hint);

    Field at(const char* key) const;                       // a key the object must have
    std::optional<Field> optional(const char* key) const;  // a key that may be absent (added in later writers)
    Field operator[](std::size_t i) const;
    std::vector<Field> items() const;  // the elements of an array
    std::size_t size() const;          // of an array

    bool is_null() const { return value_.is_null(); }
    bool is_string() const { return value_.is_string(); }
    const Json& json() const { return value_; }
    const std::string& where() const { return where_; }

    std::string string() const;
    bool boolean() const;
    std::uint64_t count() const;  // a non-negative integer
    std::int64_t integer() const;
    double number() const;  // finite
    std::optional<std::uint64_t> count_or_null() const;
    std::optional<std::string> string_or_null() const;
    std::vector<std::string> strings() const;
    // A name of E's table; "unknown <noun> 'x' (one of ...)" otherwise.
    template <NamedEnum E>
    E named() const {
        const std::string text = string();
        if (const auto e = from_name<E>(text)) return *e;
        fail(std::string("unknown ") + names_of(E{}).noun + " '" + text + "' (one of " + name_choices<E>() + ")");
    }
    void expect_string(const char* expected) const;  // a fixed value
    // The root is an object whose "schema" is `id`; else "not an rrcf <what> (schema <id>)".
    void expect_schema(const char* id, const char* what) const;

    [[noreturn]] void fail(const std::string& what) const;

private:
    const Json& value_;
    std::string where_;
    const JsonDocument* doc_;
};

}  // namespace rrcf
