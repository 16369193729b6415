#include "report/json_field.hpp"

#include <cmath>

#include "rrcf/error.hpp"
#include "util/json_input.hpp"

namespace rrcf {

namespace {
const char* type_name(const Json& v) {
    if (v.is_null()) return "null";
    if (v.is_boolean()) return "a boolean";
    if (v.is_number()) return "a number";
    if (v.is_string()) return "a string";
    if (v.is_array()) return "an array";
    return "an object";
}
}  // namespace

Field::Field(const Json& value, std::string where, const JsonDocument& doc)
    : value_(value), where_(std::move(where)), doc_(&doc) {}

Json Field::parse(const std::string& text, const std::string& source, const std::string& hint) {
    try {
        return json_input::parse(text);
    } catch (const json_input::Refused& e) {
        throw Error(source, e.what(), hint);
    }
}

void Field::fail(const std::string& what) const {
    throw Error(doc_->source, (where_.empty() ? std::string() : where_ + ": ") + what, doc_->hint);
}

Field Field::at(const char* key) const {
    if (!value_.is_object()) fail(std::string("must be an object, not ") + type_name(value_));
    const auto it = value_.find(key);
    const std::string inner = where_.empty() ? key : where_ + "." + key;
    if (it == value_.end()) throw Error(doc_->source, "missing key '" + inner + "'", doc_->hint);
    return Field(*it, inner, *doc_);
}

std::optional<Field> Field::optional(const char* key) const {
    if (!value_.is_object()) fail(std::string("must be an object, not ") + type_name(value_));
    if (!value_.contains(key)) return std::nullopt;
    return at(key);
}

std::size_t Field::size() const {
    if (!value_.is_array()) fail(std::string("must be an array, not ") + type_name(value_));
    return value_.size();
}

Field Field::operator[](std::size_t i) const {
    if (i >= size()) fail("has no element " + std::to_string(i));
    return Field(value_[i], where_ + "[" + std::to_string(i) + "]", *doc_);
}

std::vector<Field> Field::items() const {
    std::vector<Field> out;
    out.reserve(size());
    for (std::size_t i = 0; i < value_.size(); ++i)
        out.emplace_back(value_[i], where_ + "[" + std::to_string(i) + "]", *doc_);
    return out;
}

std::string Field::string() const {
    if (!value_.is_string()) fail(std::string("must be a string, not ") + type_name(value_));
    return value_.get<std::string>();
}

bool Field::boolean() const {
    if (!value_.is_boolean()) fail(std::string("must be true or false, not ") + type_name(value_));
    return value_.get<bool>();
}

std::uint64_t Field::count() const {
    if (value_.is_number_unsigned()) return value_.get<std::uint64_t>();
    if (value_.is_number_integer()) fail("must not be negative (" + value_.dump() + ")");
    fail(std::string("must be a non-negative integer, not ") + type_name(value_));
}

std::int64_t Field::integer() const {
    if (value_.is_number_integer() && !value_.is_number_unsigned()) return value_.get<std::int64_t>();
    if (value_.is_number_unsigned() && value_.get<std::uint64_t>() <= std::uint64_t(INT64_MAX))
        return static_cast<std::int64_t>(value_.get<std::uint64_t>());
    fail(std::string("must be an integer, not ") + (value_.is_number() ? "this number" : type_name(value_)));
}

double Field::number() const {
    if (!value_.is_number()) fail(std::string("must be a number, not ") + type_name(value_));
    const double v = value_.get<double>();
    if (!std::isfinite(v)) fail("must be a finite number");
    return v;
}

std::optional<std::uint64_t> Field::count_or_null() const {
    if (value_.is_null()) return std::nullopt;
    return count();
}

std::optional<std::string> Field::string_or_null() const {
    if (value_.is_null()) return std::nullopt;
    return string();
}

std::vector<std::string> Field::strings() const {
    std::vector<std::string> out;
    for (const Field& f : items()) out.push_back(f.string());
    return out;
}

void Field::expect_string(const char* expected) const {
    if (!value_.is_string() || value_.get<std::string>() != expected)
        fail("is " + (value_.is_string() ? "'" + value_.get<std::string>() + "'" : std::string(type_name(value_))) +
             ", not '" + expected + "'");
}

void Field::expect_schema(const char* id, const char* what) const {
    const std::string not_one = std::string("not an rrcf ") + what + " (schema " + id + ")";
    if (!value_.is_object() || !value_.contains("schema")) fail(not_one);
    const Json& schema = value_["schema"];
    if (!schema.is_string()) fail(not_one);
    if (schema.get<std::string>() != id) fail(not_one + ": its schema is '" + schema.get<std::string>() + "'");
}

}  // namespace rrcf
