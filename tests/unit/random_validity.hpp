#pragma once
// Random constraints and forbidden assignments for the cross-checks, with the
// same rule computed here in C++ (the mask) to check the filter against.
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "random_case.hpp"
#include "rrcf/validity.hpp"

namespace rrcf::test {

inline std::int64_t value(const Space& sp, StateIndex s, std::size_t j) {
    const Factor& f = sp.factors[j];
    const auto p = static_cast<std::int64_t>(position(sp, s, j));
    return f.kind == FactorKind::numeric ? f.lo + p : p;
}

struct RandomValidity {
    Validity validity;
    std::vector<bool> mask;
};

inline RandomValidity random_validity(const Space& sp, std::mt19937_64& rng) {
    auto pick = [&](int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); };
    const int k = static_cast<int>(sp.factors.size());
    RandomValidity r;
    std::vector<std::function<bool(StateIndex)>> rules;
    const int n = pick(1, 3);
    for (int i = 0; i < n; ++i) {
        const std::size_t a = static_cast<std::size_t>(pick(0, k - 1)), b = static_cast<std::size_t>(pick(0, k - 1));
        const std::string fa = sp.factors[a].name, fb = sp.factors[b].name;
        const int c = pick(-2, 4);
        switch (pick(0, 3)) {
            case 0:
                r.validity.constraints.push_back({fa + " != " + fb + " || " + fb + " == " + std::to_string(c), 0});
                rules.push_back([&sp, a, b, c](StateIndex s) {
                    return value(sp, s, a) != value(sp, s, b) || value(sp, s, b) == c;
                });
                break;
            case 1:
                r.validity.constraints.push_back({fa + " + " + fb + " <= " + std::to_string(c + 3), 0});
                rules.push_back([&sp, a, b, c](StateIndex s) { return value(sp, s, a) + value(sp, s, b) <= c + 3; });
                break;
            case 2:
                r.validity.constraints.push_back({"!(" + fa + " == " + std::to_string(c) + " && " + fb + " == 1)", 0});
                rules.push_back(
                    [&sp, a, b, c](StateIndex s) { return !(value(sp, s, a) == c && value(sp, s, b) == 1); });
                break;
            default: {
                ForbiddenAssignment f;
                f.text = "{random}";
                const std::uint64_t pa = static_cast<std::uint64_t>(pick(0, static_cast<int>(sp.factors[a].size) - 1));
                f.positions.emplace_back(a, pa);
                if (b != a)
                    f.positions.emplace_back(
                        b, static_cast<std::uint64_t>(pick(0, static_cast<int>(sp.factors[b].size) - 1)));
                const auto positions = f.positions;
                r.validity.forbid.push_back(f);
                rules.push_back([&sp, positions](StateIndex s) {
                    for (const auto& [j, p] : positions)
                        if (position(sp, s, j) != p) return true;
                    return false;
                });
            }
        }
    }
    r.mask.resize(sp.size);
    for (StateIndex s = 0; s < sp.size; ++s) {
        bool ok = true;
        for (const auto& rule : rules) ok = ok && rule(s);
        r.mask[s] = ok;
    }
    check_constraints(sp, r.validity, "random");
    return r;
}

// A case with constraints whose seed is valid (and some states invalid), or none.
inline bool constrained_case(std::mt19937_64& rng, Case& c, RandomValidity& v) {
    for (int tries = 0; tries < 20; ++tries) {
        c = random_case(rng);
        v = random_validity(c.space, rng);
        std::vector<StateIndex> valid;
        for (StateIndex s = 0; s < c.space.size; ++s)
            if (v.mask[s]) valid.push_back(s);
        if (valid.empty() || valid.size() == c.space.size) continue;
        c.seed = valid[std::uniform_int_distribution<std::size_t>(0, valid.size() - 1)(rng)];
        return true;
    }
    return false;
}

}  // namespace rrcf::test
