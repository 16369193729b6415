#include <catch2/catch.hpp>

#include "helpers.hpp"
#include "rrcf/error.hpp"
#include "rrcf/spec.hpp"
#include "rrcf/state.hpp"

using namespace rrcf;

TEST_CASE("states by position and by name, labels or integers", "[state]") {
    const Spec taxi = test::taxi_spec();
    const Space& sp = taxi.space;
    CHECK(parse_state(sp, "0,0,0,2", "--state") == 2);
    CHECK(parse_state(sp, "0,0,R,Y", "--state") == 2);
    CHECK(parse_state(sp, "x=0,y=0,P=R,D=Y", "--state") == 2);
    CHECK(parse_state(sp, "D=2, P=0, y=0, x=0", "--state") == 2);
    CHECK(parse_state(sp, "(0, 1, 2, 1)", "--state") == parse_state(sp, "0,1,Y,G", "--state"));
    CHECK(parse_state(sp, "[4,4,InTaxi,B]", "--state") == 499);
}

TEST_CASE("numeric factors take values, not positions", "[state]") {
    const Space sp = make_space({test::numeric("t", -2, 2)}, Metric::hybrid);
    CHECK(parse_state(sp, "-2", "s") == 0);
    CHECK(parse_state(sp, "2", "s") == 4);
    CHECK_THROWS_WITH(parse_state(sp, "3", "s"), Catch::Contains("out of domain") && Catch::Contains("[-2, 2]"));
}

TEST_CASE("bad states are errors naming the source", "[state]") {
    const Spec taxi = test::taxi_spec();
    const Space& sp = taxi.space;
    auto message = [&](const std::string& text) {
        try {
            parse_state(sp, text, "--state");
        } catch (const Error& e) {
            return e.one_line();
        }
        return std::string("no error");
    };
    CHECK(message("0,0,0").find("--state: state has 3 values, the spec has 4 factors") == 0);
    CHECK(message("0,0,0,0,0").find("has 5 values") != std::string::npos);
    CHECK(message("5,0,0,0").find("value 5 is out of domain for factor 'x'") != std::string::npos);
    CHECK(message("0,0,Q,0").find("'Q' is not a value of factor 'P'") != std::string::npos);
    CHECK(message("0,0,5,0").find("out of domain for factor 'P'") != std::string::npos);
    CHECK(message("x=0,y=0,P=R,E=Y").find("unknown factor 'E'") != std::string::npos);
    CHECK(message("x=0,y=0,P=R").find("factor 'D' is missing") != std::string::npos);
    CHECK(message("x=0,x=0,y=0,P=R,D=Y").find("given twice") != std::string::npos);
    CHECK(message("x=0,0,P=R,D=Y").find("not of the form name=value") != std::string::npos);
    CHECK(message("").find("empty state") != std::string::npos);
    CHECK(message("0,0,1.5,0").find("not a value") != std::string::npos);
}

TEST_CASE("extreme integers neither overflow nor pass (found by fuzzing)", "[state]") {
    const Space sp = make_space({test::numeric("t", -1, 2)}, Metric::hybrid);
    CHECK_THROWS_WITH(parse_state(sp, "9223372036854775807", "s"), Catch::Contains("out of domain"));
    CHECK_THROWS_WITH(parse_state(sp, "-9223372036854775808", "s"), Catch::Contains("out of domain"));
    CHECK_THROWS_WITH(
        parse_spec(
            "name: t\nfactors:\n  - {name: x, kind: numeric, range: [-9223372036854775808, 9223372036854775807]}\n"
            "actions: [a]\n",
            "s.yaml"),
        Catch::Contains("range is too large"));
}
