#include <catch2/catch.hpp>

#include "helpers.hpp"
#include "rrcf/error.hpp"
#include "rrcf/spec.hpp"
#include "rrcf/state.hpp"

using namespace rrcf;

namespace {
// The error a spec text raises, as "line: message".
std::string spec_error(const std::string& yaml) {
    try {
        parse_spec(yaml, "s.yaml");
    } catch (const Error& e) {
        return std::to_string(e.line()) + ": " + e.message();
    }
    return "no error";
}
const char* const kHead = "name: t\nactions: [a, b]\n";
}  // namespace

TEST_CASE("the shipped Taxi-v3 spec", "[spec]") {
    const Spec s = test::taxi_spec();
    CHECK(s.name == "taxi-v3");
    REQUIRE(s.space.factors.size() == 4);
    CHECK(s.space.factors[2].labels == std::vector<std::string>{"R", "G", "Y", "B", "InTaxi"});
    CHECK(s.actions.size() == 6);
    CHECK(s.space.metric == Metric::hybrid);
    CHECK(action_id(s, "PICKUP", "x") == 4);
    CHECK(action_id(s, "5", "x") == 5);
    CHECK_THROWS_AS(action_id(s, "6", "x"), Error);
    CHECK_THROWS_AS(action_id(s, "JUMP", "x"), Error);
}

TEST_CASE("factor kinds, weights, frozen, cyclic labels, symbolic alias", "[spec]") {
    const Spec s = parse_spec(std::string(kHead) +
                                  "distance: manhattan\n"
                                  "factors:\n"
                                  "  - {name: x, kind: numeric, range: [-1, 3], weight: 2}\n"
                                  "  - {name: c, kind: symbolic, size: 3, frozen: true}\n"
                                  "  - {name: h, kind: cyclic, size: 4, labels: [E, S, W, N]}\n",
                              "s.yaml");
    CHECK(s.space.factors[0].lo == -1);
    CHECK(s.space.factors[0].size == 5);
    CHECK(s.space.factors[0].weight == 2);
    CHECK(s.space.factors[1].kind == FactorKind::categorical);
    CHECK(s.space.factors[1].frozen);
    CHECK(s.space.factors[2].labels.size() == 4);
    CHECK(s.space.metric == Metric::manhattan);
    CHECK(s.space.size == 60);
}

TEST_CASE("spec errors name the line and the key", "[spec]") {
    const std::string f = "factors:\n  - {name: x, kind: numeric, range: [0, 4]}\n";
    CHECK(spec_error(std::string(kHead) + f + "colour: red\n") == "5: unknown key 'colour' in the spec");
    CHECK(spec_error(std::string(kHead) + "factors:\n  - {name: x, kind: numeric, range: [4, 0]}\n")
              .find("4: factor 'x' range [4, 0] is empty or reversed") == 0);
    CHECK(spec_error(std::string(kHead) + "factors:\n  - {name: x, kind: numeric, range: [0, a]}\n") ==
          "4: factor 'x' range hi must be an integer");
    CHECK(spec_error(std::string(kHead) + "factors:\n  - {name: x, kind: numeric, range: [0, 1], step: 2}\n") ==
          "4: unknown key 'step' in factor 'x'");
    CHECK(spec_error(std::string(kHead) + "factors:\n  - {name: x, kind: real, range: [0, 1]}\n") ==
          "4: unknown kind 'real' for factor 'x'");
    CHECK(spec_error(std::string(kHead) + f + "  - {name: x, kind: categorical, values: [a]}\n") ==
          "5: duplicate factor name 'x'");
    CHECK(spec_error("name: t\nactions: [a, a]\n" + f) == "2: duplicate action 'a'");
    CHECK(spec_error(std::string(kHead) + "factors:\n  - {name: c, kind: categorical, values: []}\n") ==
          "4: factor 'c' values is empty");
    CHECK(spec_error(std::string(kHead) + "factors:\n  - {name: c, kind: categorical, values: [a, a]}\n") ==
          "4: duplicate value 'a' in factor 'c' values");
    CHECK(spec_error(std::string(kHead) + "factors:\n  - {name: c, kind: cyclic}\n") ==
          "4: factor 'c' needs 'values' or 'size'");
    CHECK(spec_error(std::string(kHead) + "factors:\n  - {name: c, kind: cyclic, size: 0}\n") ==
          "4: factor 'c' size must be a positive integer");
    CHECK(spec_error(std::string(kHead) + f + "distance: euclid\n") == "5: unknown distance 'euclid'");
    CHECK(spec_error(std::string(kHead) + "factors:\n  - {name: x, kind: numeric, range: [0, 1], weight: 0}\n") ==
          "4: factor 'x' weight must be a positive integer");
    CHECK(spec_error(std::string(kHead) + "factors:\n  - {name: x, kind: numeric, range: [0, 1], frozen: maybe}\n") ==
          "4: factor 'x' frozen must be true or false");
    CHECK(spec_error(std::string(kHead) + "factors: []\n") == "3: factors is empty");
    CHECK(spec_error(std::string(kHead)) == "1: the spec has no 'factors'");
    CHECK(spec_error("name: t\n" + f) == "1: the spec has no 'actions'");
    CHECK(spec_error(std::string(kHead) + "factors:\n  - {name: 2x, kind: numeric, range: [0, 1]}\n") ==
          "4: factor name '2x' is not an identifier");
    CHECK(spec_error("name: [t\n").find("YAML syntax error") != std::string::npos);
    CHECK(spec_error("") == "0: the spec is empty");
    std::string huge = std::string(kHead) + "factors:\n";
    for (int i = 0; i < 8; ++i) huge += "  - {name: f" + std::to_string(i) + ", kind: numeric, range: [0, 999999]}\n";
    CHECK(spec_error(huge).find("4: the space has more than 2^63 states") == 0);
}

TEST_CASE("load_spec reports unreadable files", "[spec]") {
    CHECK_THROWS_WITH(load_spec("/nonexistent/spec.yaml"), Catch::Contains("/nonexistent/spec.yaml"));
    CHECK_THROWS_WITH(load_spec(test::temp_dir()), Catch::Contains("is a directory"));
}

TEST_CASE("YAML inputs must be UTF-8, and error lines stay UTF-8", "[spec][utf8]") {
    const std::string head = "name: u\nfactors: [{name: x, kind: numeric, range: [0, 1]}]\nactions: [";
    CHECK_NOTHROW(parse_spec(head + "\"caf\xc3\xa9\", \"\xe2\x82\xac\", \"\xf0\x9f\x98\x80\"]\n", "ok.yaml"));
    for (const std::string bad :
         {"\xff", "\xc3", "\xc0\xaf", "\xe0\x80\xaf", "\xed\xa0\x80", "\xf4\x90\x80\x80", "\x80", "\xe2\x82"}) {
        INFO("bytes " << bad.size());
        CHECK_THROWS_WITH(parse_spec(head + "\"a" + bad + "b\"]\n", "bad.yaml"),
                          Catch::Contains("bad.yaml:3: byte") && Catch::Contains("is not valid UTF-8"));
    }
    const Error e("f\xff.csv", "unknown value 'caf\xc3\xa9\xc3'");
    CHECK(e.one_line() == "f\\xff.csv: unknown value 'caf\xc3\xa9\\xc3'");
}

TEST_CASE("template slots: a factor at several positions, each position for one factor", "[spec]") {
    const std::string head = std::string(kHead) +
                             "factors:\n  - {name: x, kind: numeric, range: [1, 4]}\n"
                             "  - {name: d, kind: cyclic, values: [r, d, l, u]}\n"
                             "observation:\n  encoding: template\n  base: [9, 9, 9, 9, 9]\n";
    const Spec spec = parse_spec(head + "  slots: {d: [0, 3], x: 4}\n", "s.yaml");
    const Observation obs = resolve(spec.observation, spec.space);
    std::vector<float> row(5);
    encode(obs, spec.space, parse_state(spec.space, "3,l", "s"), row.data());
    CHECK(row == std::vector<float>{2, 9, 9, 2, 3});  // d = l (position 2) at 0 and 3, x = 3 at 4
    CHECK(spec_error(head + "  slots: {d: [0, 3], x: 3}\n") ==
          "9: observation slot 3 is given to 'd' already");
    CHECK(spec_error(head + "  slots: {d: [1, 1]}\n") == "9: observation slot 1 is given to 'd' already");
    CHECK(spec_error(head + "  slots: {d: []}\n") == "9: observation slot list is empty");
    CHECK(spec_error(head + "  slots: {d: [0, x]}\n").find("9: observation slot") == 0);
}
