#pragma once
// Random small cases for the cross-checks: a space of mixed kinds (weights,
// frozen factors, every metric), a blobby random policy and a seed.
#include <random>
#include <vector>

#include "helpers.hpp"
#include "rrcf/space.hpp"

namespace rrcf::test {

struct Case {
    Space space;
    std::vector<ActionId> actions;
    StateIndex seed = 0;
};

// The action of the nearest of `n_centres` random centres, and for a random
// 0..noise_steps times noise_unit percent of the states a random action.
inline std::vector<ActionId> blobby_actions(const Space& sp, std::mt19937_64& rng, int n_actions, int n_centres,
                                            int noise_steps, int noise_unit) {
    auto pick = [&](int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); };
    std::vector<StateIndex> centres;
    std::vector<ActionId> centre_action;
    for (int i = 0; i < n_centres; ++i) {
        centres.push_back(std::uniform_int_distribution<StateIndex>(0, sp.size - 1)(rng));
        centre_action.push_back(pick(0, n_actions - 1));
    }
    const int noise = pick(0, noise_steps) * noise_unit;  // percent
    std::vector<ActionId> actions(sp.size);
    for (StateIndex s = 0; s < sp.size; ++s) {
        std::size_t best = 0;
        for (std::size_t i = 1; i < centres.size(); ++i)
            if (distance(sp, s, centres[i]) < distance(sp, s, centres[best])) best = i;
        actions[s] = pick(0, 99) < noise ? pick(0, n_actions - 1) : centre_action[best];
    }
    return actions;
}

// The shape of sized_case's spaces.
struct CaseShape {
    int min_factors = 1, max_factors = 5;
    std::uint64_t max_states = 1 << 16;
    int max_values = 60;  // per factor, before max_states cuts it
    int min_actions = 1, min_centres = 1;
};

// Larger spaces than random_case's: up to max_states states in a few factors
// of every kind (weights, frozen factors, every metric), a blobby policy with
// little noise, and a seed.
inline Case sized_case(std::mt19937_64& rng, const CaseShape& shape) {
    auto pick = [&](int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); };
    std::vector<Factor> fs;
    const int k = pick(shape.min_factors, shape.max_factors);
    std::uint64_t size = 1;
    for (int j = 0; j < k; ++j) {
        Factor f;
        f.name = "f" + std::to_string(j);
        f.kind = static_cast<FactorKind>(pick(0, 2));
        const std::uint64_t room = shape.max_states / size;
        f.size = std::max<std::uint64_t>(
            1, std::min<std::uint64_t>(room, static_cast<std::uint64_t>(pick(1, shape.max_values))));
        size *= f.size;
        f.weight = static_cast<std::uint64_t>(pick(0, 2) ? 1 : pick(1, 3));
        f.frozen = pick(0, 9) == 0;
        fs.push_back(f);
    }
    Case c;
    c.space = make_space(fs, static_cast<Metric>(pick(0, 5) < 4 ? 0 : pick(1, 2)));
    const int n_actions = pick(shape.min_actions, 4), n_centres = pick(shape.min_centres, 6);
    c.actions = blobby_actions(c.space, rng, n_actions, n_centres, 2, 1);
    c.seed = std::uniform_int_distribution<StateIndex>(0, c.space.size - 1)(rng);
    return c;
}

inline Case random_case(std::mt19937_64& rng) {
    auto pick = [&](int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); };
    std::vector<Factor> fs;
    const int k = pick(1, 4);
    const bool weighted = pick(0, 1);
    for (int j = 0; j < k; ++j) {
        Factor f;
        f.name = "f" + std::to_string(j);
        f.kind = static_cast<FactorKind>(pick(0, 2));
        f.size = static_cast<std::uint64_t>(pick(1, k <= 2 ? 7 : 5));
        f.lo = f.kind == FactorKind::numeric ? pick(-3, 3) : 0;
        f.weight = weighted ? static_cast<std::uint64_t>(pick(1, 3)) : 1;
        f.frozen = pick(0, 6) == 0;
        fs.push_back(f);
    }
    Case c;
    c.space = make_space(fs, static_cast<Metric>(pick(0, 5) < 4 ? 0 : pick(1, 2)));
    const Space& sp = c.space;
    // Blobby policies: the action of the nearest of a few centres, plus noise,
    // so regions are large and irregular; sometimes constant.
    const int n_actions = pick(1, 4);
    const int n_centres = pick(1, 5);
    c.actions = blobby_actions(sp, rng, n_actions, n_centres, 3, 5);
    c.seed = std::uniform_int_distribution<StateIndex>(0, sp.size - 1)(rng);
    return c;
}

}  // namespace rrcf::test
