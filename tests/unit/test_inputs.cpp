// The shared readers every input goes through: JSON (depth, duplicate keys),
// YAML (duplicate keys anywhere in the document), and the escaping of text
// printed from inputs.
#include <catch2/catch.hpp>

#include "rrcf/error.hpp"
#include "rrcf/spelling.hpp"
#include "spec/yaml_util.hpp"
#include "util/csv.hpp"
#include "util/json_input.hpp"
#include "util/utf8.hpp"

using namespace rrcf;

namespace {
std::string refusal(const std::string& text, int depth = json_input::kMaxDepth) {
    try {
        json_input::parse(text, depth);
    } catch (const json_input::Refused& e) {
        return e.what();
    }
    return "accepted";
}

std::string nested(int levels, char open, char close) {
    return std::string(static_cast<std::size_t>(levels), open) + std::string(static_cast<std::size_t>(levels), close);
}
}  // namespace

TEST_CASE("JSON input: nesting up to the limit, not past it", "[inputs]") {
    CHECK(refusal(nested(64, '[', ']')) == "accepted");
    CHECK(refusal(nested(65, '[', ']')) == "nested more than 64 deep");
    CHECK(refusal(nested(8, '[', ']'), 8) == "accepted");
    CHECK(refusal(nested(9, '[', ']'), 8) == "nested more than 8 deep");
    std::string objects;
    for (int i = 0; i < 65; ++i) objects += "{\"a\": ";
    objects += "1" + std::string(65, '}');
    CHECK(refusal(objects) == "nested more than 64 deep");
    CHECK(refusal(nested(1000000, '[', ']')) == "nested more than 64 deep");  // refused, not a stack overflow
    CHECK(refusal("[1, [2, [3]], {\"a\": [4]}]") == "accepted");
}

TEST_CASE("JSON input: a key twice in one object is refused, in any object", "[inputs]") {
    CHECK(refusal(R"({"x": 1, "x": 2})") == "key 'x' twice in one object");
    CHECK(refusal(R"({"a": {"x": 1, "y": 2, "x": 3}})") == "key 'x' twice in one object");
    CHECK(refusal(R"([{"x": 1}, {"x": 2}])") == "accepted");       // siblings each have their own keys
    CHECK(refusal(R"({"x": {"x": {"x": 1}}})") == "accepted");     // nested objects too
    CHECK(refusal(R"({"a": [{"x": 1}], "x": 2})") == "accepted");  // a key of an inner object is not the outer's
    CHECK(refusal(R"({"a": 1, "b": {"c": 2}, "a": 3})") == "key 'a' twice in one object");
    const auto parsed = json_input::parse(R"({"b": 1, "a": 2})");
    CHECK(parsed.begin().key() == "b");  // ordered as written
}

TEST_CASE("JSON input: syntax errors and out-of-range numbers", "[inputs]") {
    CHECK(refusal("{\"a\": ") == "not valid JSON (truncated or damaged)");
    CHECK(refusal("1e999999") == "not valid JSON (truncated or damaged)");
    CHECK(refusal("[1] [2]") == "not valid JSON (truncated or damaged)");
    CHECK(refusal("  {\"a\": 1}\n") == "accepted");
}

TEST_CASE("YAML input: a key twice in any mapping is refused with both lines", "[inputs]") {
    const auto error = [](const std::string& text) -> std::string {
        try {
            yaml::parse(text, "f.yaml");
        } catch (const Error& e) {
            return std::to_string(e.line()) + ": " + e.message();
        }
        return "accepted";
    };
    CHECK(error("a: 1\nb: 2\na: 3\n") == "3: key 'a' twice in one mapping (first on line 1)");
    CHECK(error("list:\n  - {x: 1, x: 2}\n") == "2: key 'x' twice in one mapping (first on line 2)");
    CHECK(error("m:\n  k: 1\n  j:\n    k: 2\n") == "accepted");  // a key in an inner mapping is its own
    CHECK(error("- {x: 1}\n- {x: 2}\n") == "accepted");
    CHECK(error("a: &v [1, 2]\nb: *v\nc: *v\n") == "accepted");  // aliases are fine
}

TEST_CASE("printable: controls, C1, DEL, bidi overrides and bad bytes escaped, the rest kept", "[inputs]") {
    CHECK(utf8::printable("plain ρ ⇒ é") == "plain ρ ⇒ é");
    CHECK(utf8::printable("\x1b]52;c;x\x07") == "\\x1b]52;c;x\\x07");
    CHECK(utf8::printable("a\nb\tc") == "a\\x0ab\\x09c");
    CHECK(utf8::printable("a\nb\tc", "\n") == "a\nb\\x09c");
    CHECK(utf8::printable("\x7f") == "\\x7f");
    CHECK(utf8::printable("\xc2\x9b"
                          "31m") == "\\u009b31m");                                   // CSI as one code point
    CHECK(utf8::printable("\xc2\x80\xc2\x9f\xc2\xa0") == "\\u0080\\u009f\xc2\xa0");  // U+00A0 is printable
    CHECK(utf8::printable("\xe2\x80\xae"
                          "evil") == "\\u202eevil");
    CHECK(utf8::printable("\xe2\x81\xa6\xe2\x81\xa9") == "\\u2066\\u2069");
    CHECK(utf8::printable("\xe2\x80\xaf") == "\xe2\x80\xaf");  // U+202F, next to the overrides, is kept
    CHECK(utf8::printable("\xff"
                          "a") == "\\xffa");
    CHECK(utf8::printable(std::string("a\0b", 3)) == "a\\x00b");
    const std::string once = utf8::printable("\x1b[2J\xc2\x9b");
    CHECK(utf8::printable(once) == once);  // escaping twice changes nothing
}

TEST_CASE("error lines escape C1 controls too", "[inputs]") {
    const Error e("f\xc2\x9b.yaml", 3, "bad \x1b[31m", "hint\nhere");
    CHECK(e.one_line() == "f\\u009b.yaml:3: bad \\x1b[31m (hint here)");
}

TEST_CASE("did you mean: a swap of two letters is one edit", "[inputs]") {
    CHECK(edit_distance("rnage", "range") == 1);
    CHECK(edit_distance("rnage", "name") == 2);
    CHECK(edit_distance("", "abc") == 3);
    CHECK(edit_distance("abc", "abc") == 0);
    CHECK(edit_distance("ca", "abc") == 3);  // no substring edited twice (optimal string alignment)
    CHECK(edit_distance("kitten", "sitting") == 3);
    CHECK(did_you_mean("rnage", {"name", "kind", "range", "values"}) == "did you mean 'range'? ");
    CHECK(did_you_mean("coll", {"row", "col"}) == "did you mean 'col'? ");
    CHECK(did_you_mean("zzzzzz", {"row", "col"}).empty());
    CHECK(did_you_mean("p", {"x", "y", "P", "D"}) == "did you mean 'P'? ");  // only the case differs: however short
    CHECK(did_you_mean("intaxi", {"R", "InTaxi"}) == "did you mean 'InTaxi'? ");
    CHECK(did_you_mean("q", {"x", "y", "P", "D"}).empty());
}

TEST_CASE("CSV cells: every special character quoted, formulas neutralised, read back as written", "[inputs]") {
    CHECK(csv::cell("plain") == "plain");
    CHECK(csv::cell("a\"b") == "\"a\"\"b\"");  // a quote without a comma is quoted too
    CHECK(csv::cell("a,b") == "\"a,b\"");
    CHECK(csv::cell("a\nb") == "\"a\nb\"");
    CHECK(csv::cell("a\rb") == "\"a\rb\"");
    CHECK(csv::cell("=1+1") == "'=1+1");
    CHECK(csv::cell("@SUM(A1)") == "'@SUM(A1)");
    CHECK(csv::cell("+x,y") == "\"'+x,y\"");
    CHECK(csv::cell("-3") == "-3");  // a number stays a number
    CHECK(csv::cell("-12") == "-12");
    CHECK(csv::cell("\tx") == "'\tx");
    for (const std::string text : {"a\"b", "a,b", "\"", "\"\"", ",", "x\"y,z\"", "P R→G ⇒ SOUTH"}) {
        const auto cells = csv::split(csv::cell(text) + ",end", "t.csv", 1);
        REQUIRE(cells.size() == 2);
        CHECK(cells[0] == text);
        CHECK(cells[1] == "end");
    }
}
