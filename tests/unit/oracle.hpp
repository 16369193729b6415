#pragma once
// A plain, definitional computation of robustness regions and minimal
// counterfactuals over an explicitly enumerated space, written from the
// definitions on factor positions (not the search's index arithmetic), to
// cross-check the search.
#include <algorithm>
#include <deque>
#include <limits>
#include <optional>
#include <set>
#include <vector>

#include "rrcf/space.hpp"

namespace rrcf::test {

struct Oracle {
    const Space& space;
    std::vector<ActionId> actions;  // pi(s) for every state index
    StateIndex seed;
    std::vector<bool> valid = {};  // empty: every state is valid

    bool ok(StateIndex s) const { return valid.empty() || valid[s]; }

    FactorKind kind(std::size_t j) const {
        if (space.metric == Metric::manhattan) return FactorKind::numeric;
        if (space.metric == Metric::hamming) return FactorKind::categorical;
        return space.factors[j].kind;
    }

    Distance dist(const Positions& a, const Positions& b) const {
        Distance d = 0;
        for (std::size_t j = 0; j < a.size(); ++j) {
            const std::int64_t diff = std::llabs(static_cast<std::int64_t>(a[j]) - static_cast<std::int64_t>(b[j]));
            const std::int64_t n = static_cast<std::int64_t>(space.factors[j].size);
            std::int64_t term = 0;
            if (kind(j) == FactorKind::numeric)
                term = diff;
            else if (kind(j) == FactorKind::categorical)
                term = diff != 0;
            else
                term = std::min(diff, n - diff);
            d += static_cast<Distance>(term) * space.factors[j].weight;
        }
        return d;
    }
    Distance dist(StateIndex a, StateIndex b) const { return dist(positions_of(space, a), positions_of(space, b)); }

    // States one unit perturbation away, by the definition of each kind.
    std::vector<StateIndex> neighbours(StateIndex s) const {
        std::vector<StateIndex> out;
        const Positions p = positions_of(space, s);
        for (std::size_t j = 0; j < p.size(); ++j) {
            if (space.factors[j].frozen) continue;
            const std::uint64_t n = space.factors[j].size;
            for (std::uint64_t v = 0; v < n; ++v) {
                if (v == p[j]) continue;
                const std::uint64_t diff = v > p[j] ? v - p[j] : p[j] - v;
                bool unit = false;
                if (kind(j) == FactorKind::numeric)
                    unit = diff == 1;
                else if (kind(j) == FactorKind::categorical)
                    unit = true;
                else
                    unit = diff == 1 || diff == n - 1;
                if (!unit) continue;
                Positions q = p;
                q[j] = v;
                out.push_back(state_index(space, q));
            }
        }
        return out;
    }

    bool in_slice(StateIndex s) const {  // frozen factors at the seed's values
        for (std::size_t j = 0; j < space.factors.size(); ++j)
            if (space.factors[j].frozen && position(space, s, j) != position(space, seed, j)) return false;
        return true;
    }

    // The connected component of the seed among seed-action states inside the ball.
    std::set<StateIndex> region(Distance ball = std::numeric_limits<Distance>::max()) const {
        std::set<StateIndex> r{seed};
        std::deque<StateIndex> q{seed};
        while (!q.empty()) {
            const StateIndex s = q.front();
            q.pop_front();
            for (StateIndex t : neighbours(s))
                if (ok(t) && actions[t] == actions[seed] && dist(seed, t) <= ball && r.insert(t).second) q.push_back(t);
        }
        return r;
    }

    // Non-seed-action neighbours of the region (inside the ball).
    std::set<StateIndex> boundary(const std::set<StateIndex>& r,
                                  Distance ball = std::numeric_limits<Distance>::max()) const {
        std::set<StateIndex> c;
        for (StateIndex s : r)
            for (StateIndex t : neighbours(s))
                if (ok(t) && actions[t] != actions[seed] && dist(seed, t) <= ball) c.insert(t);
        return c;
    }

    // The nearest valid states of the slice whose action `wanted` accepts.
    template <class Wanted>
    std::set<StateIndex> nearest(Wanted&& wanted, std::optional<Distance>& d) const {
        std::set<StateIndex> m;
        d.reset();
        for (StateIndex s = 0; s < space.size; ++s) {
            if (!in_slice(s) || !ok(s) || !wanted(actions[s])) continue;
            const Distance ds = dist(seed, s);
            if (!d || ds < *d) {
                d = ds;
                m.clear();
            }
            if (ds == *d) m.insert(s);
        }
        return m;
    }

    // The nearest invalid state of the slice, if any.
    std::optional<Distance> nearest_invalid() const {
        std::optional<Distance> d;
        for (StateIndex s = 0; s < space.size; ++s)
            if (in_slice(s) && !ok(s)) d = d ? std::min(*d, dist(seed, s)) : dist(seed, s);
        return d;
    }

    // rho: the minimum distance over every counterfactual state of the slice.
    std::optional<Distance> rho() const {
        std::optional<Distance> best;
        for (StateIndex s = 0; s < space.size; ++s)
            if (in_slice(s) && ok(s) && actions[s] != actions[seed])
                best = best ? std::min(*best, dist(seed, s)) : dist(seed, s);
        return best;
    }

    // What a set of opened states proves about the nearest counterfactual: the
    // nearest one among them, `found`, is the global one when no state of
    // `reachable` left unopened lies nearer (radius), and every tie is among them
    // when none lies as near (tied). Flags are exactly these, whatever the order.
    struct Proof {
        std::optional<Distance> found;
        bool radius = false, tied = false;
    };
    Proof proof(const std::set<StateIndex>& opened, const std::set<StateIndex>& reachable) const {
        Proof p;
        std::optional<Distance> unopened;
        for (StateIndex s : reachable) {
            const Distance d = dist(seed, s);
            if (!opened.count(s))
                unopened = unopened ? std::min(*unopened, d) : d;
            else if (ok(s) && actions[s] != actions[seed])
                p.found = p.found ? std::min(*p.found, d) : d;
        }
        if (p.found) {
            p.radius = !unopened || *p.found <= *unopened;
            p.tied = !unopened || *p.found < *unopened;
        } else {
            p.radius = p.tied = !unopened;  // everything opened: proven absent
        }
        return p;
    }

    std::set<StateIndex> minimal() const {
        std::set<StateIndex> m;
        const auto r = rho();
        for (StateIndex s = 0; s < space.size; ++s)
            if (r && in_slice(s) && ok(s) && actions[s] != actions[seed] && dist(seed, s) == *r) m.insert(s);
        return m;
    }
};

}  // namespace rrcf::test
