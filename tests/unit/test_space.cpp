#include <catch2/catch.hpp>

#include <set>

#include "helpers.hpp"
#include "rrcf/space.hpp"

using namespace rrcf;
using namespace rrcf::test;

namespace {
std::set<StateIndex> neighbours(const Space& space, StateIndex s) {
    std::set<StateIndex> out;
    for_each_neighbour(space, s, [&](StateIndex t, std::size_t j, std::uint64_t p, std::uint64_t q) {
        REQUIRE(out.insert(t).second);
        REQUIRE(position(space, s, j) == p);
        REQUIRE(position(space, t, j) == q);
    });
    return out;
}
}  // namespace

TEST_CASE("the state index is row-major mixed radix (Gymnasium's Taxi index)", "[space]") {
    const Spec taxi = taxi_spec();
    const Space& sp = taxi.space;
    REQUIRE(sp.size == 500);
    for (std::uint64_t x = 0; x < 5; ++x)
        for (std::uint64_t y = 0; y < 5; ++y)
            for (std::uint64_t p = 0; p < 5; ++p)
                for (std::uint64_t d = 0; d < 4; ++d) {
                    const Positions pos{x, y, p, d};
                    const StateIndex s = state_index(sp, pos);
                    CHECK(s == ((x * 5 + y) * 5 + p) * 4 + d);
                    CHECK(positions_of(sp, s) == pos);
                }
}

TEST_CASE("hybrid distance: Manhattan on numeric, Hamming on categorical, ring on cyclic, weighted", "[space]") {
    const Space sp =
        make_space({numeric("a", -2, 5, 2), categorical("c", {"r", "g", "b"}, 3), cyclic("h", 6)}, Metric::hybrid);
    auto s = [&](std::uint64_t a, std::uint64_t c, std::uint64_t h) { return state_index(sp, Positions{a, c, h}); };
    CHECK(distance(sp, s(0, 0, 0), s(0, 0, 0)) == 0);
    CHECK(distance(sp, s(0, 0, 0), s(3, 0, 0)) == 6);  // 2 * |3|
    CHECK(distance(sp, s(0, 0, 0), s(0, 2, 0)) == 3);  // 3 * [r != b]
    CHECK(distance(sp, s(0, 0, 0), s(0, 0, 5)) == 1);  // min(5, 6-5)
    CHECK(distance(sp, s(0, 0, 1), s(0, 0, 4)) == 3);
    CHECK(distance(sp, s(7, 1, 2), s(0, 2, 5)) == 14 + 3 + 3);
}

TEST_CASE("manhattan and hamming override every factor's kind", "[space]") {
    const std::vector<Factor> fs{numeric("a", 0, 4), categorical("c", {"r", "g", "b", "y"}), cyclic("h", 6)};
    const Space man = make_space(fs, Metric::manhattan);
    const Space ham = make_space(fs, Metric::hamming);
    const StateIndex o = state_index(man, Positions{0, 0, 0});
    const StateIndex t = state_index(man, Positions{3, 3, 5});
    CHECK(distance(man, o, t) == 3 + 3 + 5);
    CHECK(distance(ham, o, t) == 3);
    CHECK(neighbours(man, o).size() == 3);  // a+1, c+1, h+1 (no wrap)
    CHECK(neighbours(ham, o).size() == 4 + 3 + 5);
}

TEST_CASE("unit perturbations per kind, frozen factors and one-value domains", "[space]") {
    Factor frozen = numeric("f", 0, 3);
    frozen.frozen = true;
    const Space sp = make_space({numeric("a", 0, 2), categorical("c", {"r", "g", "b"}), cyclic("h", 4), frozen,
                                 cyclic("two", 2), cyclic("one", 1)},
                                Metric::hybrid);
    auto s = [&](Positions p) { return state_index(sp, p); };
    // a at the lower edge: only +1; c: the two others; h at 0: 1 and 3; two: the other value once.
    const auto n = neighbours(sp, s({0, 0, 0, 1, 0, 0}));
    const std::set<StateIndex> expected{s({1, 0, 0, 1, 0, 0}), s({0, 1, 0, 1, 0, 0}), s({0, 2, 0, 1, 0, 0}),
                                        s({0, 0, 1, 1, 0, 0}), s({0, 0, 3, 1, 0, 0}), s({0, 0, 0, 1, 1, 0})};
    CHECK(n == expected);
    const auto m = neighbours(sp, s({1, 0, 0, 1, 0, 0}));
    CHECK(m.count(s({0, 0, 0, 1, 0, 0})));
    CHECK(m.count(s({2, 0, 0, 1, 0, 0})));
    for (StateIndex t : m) CHECK(position(sp, t, 3) == 1);  // frozen never changes
    CHECK(max_step(sp) == 1);
}

TEST_CASE("make_space rejects what cannot be a space", "[space]") {
    CHECK_THROWS(make_space({}, Metric::hybrid));
    CHECK_THROWS(make_space({numeric("a", 0, 1), numeric("a", 0, 1)}, Metric::hybrid));
    Factor empty = cyclic("e", 1);
    empty.size = 0;
    CHECK_THROWS(make_space({empty}, Metric::hybrid));
    std::vector<Factor> huge;
    for (int i = 0; i < 7; ++i) huge.push_back(numeric("f" + std::to_string(i), 0, 999999));
    CHECK_THROWS_WITH(make_space(huge, Metric::hybrid), Catch::Contains("2^63"));
}

TEST_CASE("state text uses labels and numeric values", "[space]") {
    const Spec taxi = taxi_spec();
    CHECK(state_text(taxi.space, 2) == "(x=0,y=0,P=R,D=Y)");
    const Space sp = make_space({numeric("t", -3, 3)}, Metric::hybrid);
    CHECK(value_text(sp.factors[0], 0) == "-3");
}
