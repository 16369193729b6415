// Each claim of a report, checked from the definitions: policy answers for the
// listed states, their neighbours, and the ball nearer than rho. Nothing here
// shares code with the search (a claim is checked, not recomputed the same way).
#include "rrcf/verify.hpp"

#include <algorithm>
#include <iomanip>
#include <sstream>
#include <unordered_map>
#include <unordered_set>

#include "rrcf/decision_margin.hpp"
#include "rrcf/validity.hpp"
#include "util/utf8.hpp"

namespace rrcf {

namespace {

struct FalseClaim {
    std::string what;
};

class Verifier {
public:
    Verifier(const Spec& spec, Policy& policy, const StoredReport& report)
        : spec_(spec), space_(spec.space), policy_(policy), r_(report),
          validity_(make_state_filter(space_, spec.validity)), seed_pos_(positions_of(space_, report.seed)) {}

    VerifyResult run() {
        try {
            check_consistency();
            check_seed();
            if (r_.region) {
                check_region();
                find_boundary();
                check_region_closed();
            } else if (r_.region_boxes) {
                check_boxes();
            } else {
                result_.unchecked.push_back("the region and its completeness (the report does not list the region)");
            }
            check_boundary();
            check_minimal();
            check_radius();
            check_targets();
        } catch (const FalseClaim& f) {
            result_.holds = false;
            result_.false_claim = f.what;
        }
        result_.policy_answers = answers_.size() + streamed_;
        return result_;
    }

private:
    // --- the policy, asked once per state, in batches
    void ask(std::vector<StateIndex> states) {
        // Invalid states are never asked (a table need not have them): a report that
        // lists one is caught by the validity check before its action is read.
        states.erase(std::remove_if(states.begin(), states.end(),
                                    [&](StateIndex s) { return answers_.count(s) > 0 || !valid(s); }),
                     states.end());
        std::sort(states.begin(), states.end());
        states.erase(std::unique(states.begin(), states.end()), states.end());
        constexpr std::size_t kBatch = 4096;
        std::vector<ActionId> actions;
        for (std::size_t first = 0; first < states.size(); first += kBatch) {
            const std::span<const StateIndex> chunk(states.data() + first, std::min(kBatch, states.size() - first));
            actions.assign(chunk.size(), 0);
            policy_.act(chunk, actions);
            for (std::size_t i = 0; i < chunk.size(); ++i) answers_[chunk[i]] = actions[i];
        }
    }
    ActionId action(StateIndex s) {
        if (auto it = answers_.find(s); it != answers_.end()) return it->second;
        if (!valid(s)) fail(state(s) + ": not a valid state, so it takes no action");
        ask({s});
        return answers_.at(s);
    }
    bool valid(StateIndex s) const { return !validity_ || validity_->valid(s); }

    // --- words for a person
    std::string state(StateIndex s) const { return state_text(space_, s); }
    const std::string& label(ActionId a) const { return spec_.actions[static_cast<std::size_t>(a)]; }
    [[noreturn]] void fail(const std::string& what) const { throw FalseClaim{what}; }
    void holds(const std::string& what) { result_.checked.push_back(what); }

    // --- claims
    // Fields that must agree with each other: labels with actions, distances and
    // changes with states, sizes with lists.
    void check_counterfactual(const char* list, const StoredCounterfactual& c) const {
        const std::string where = std::string(list) + " " + state(c.state);
        if (c.labelled != c.action)
            fail(where + ": action " + std::to_string(c.action) + " is labelled " + label(c.labelled) + ", not " +
                 label(c.action));
        const Distance d = distance(space_, r_.seed, c.state);
        if (c.distance != d)
            fail(where + ": distance " + std::to_string(c.distance) + ", but d(seed, state) = " + std::to_string(d));
        std::vector<FactorChange> changes;
        for (std::size_t j = 0; j < space_.factors.size(); ++j) {
            const std::uint64_t p = position(space_, c.state, j);
            if (p != seed_pos_[j]) changes.push_back({j, seed_pos_[j], p});
        }
        if (c.changes != changes) fail(where + ": its changes are not those between the seed and the state");
    }

    void check_consistency() {
        std::size_t n = 0;
        if (r_.seed_labelled != r_.seed_action)
            fail("seed: action " + std::to_string(r_.seed_action) + " is labelled " + label(r_.seed_labelled));
        if (r_.region) {
            std::vector<StateIndex> sorted = *r_.region;
            std::sort(sorted.begin(), sorted.end());
            if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end())
                fail("region: a state is listed twice");
            if (sorted.size() != r_.region_size)
                fail("region: " + std::to_string(sorted.size()) + " states listed, region.size says " +
                     std::to_string(r_.region_size));
        }
        for (const auto& c : r_.minimal) check_counterfactual("minimal", c), ++n;
        if (r_.boundary) {
            for (const auto& c : *r_.boundary) check_counterfactual("boundary", c), ++n;
            if (r_.boundary->size() != r_.boundary_size)
                fail("boundary: " + std::to_string(r_.boundary->size()) + " listed, boundary_size says " +
                     std::to_string(r_.boundary_size));
        }
        for (const StoredCounterfactual& c : r_.minimal) {
            if (c.distance != r_.minimal.front().distance) fail("minimal: its states lie at different distances");
            if (r_.rho && c.distance != *r_.rho)
                fail("minimal " + state(c.state) + ": at distance " + std::to_string(c.distance) +
                     ", not rho = " + std::to_string(*r_.rho));
        }
        if (r_.status == CounterfactualStatus::found && !r_.rho) fail("counterfactuals: status found without a rho");
        for (const StoredTarget& t : r_.targets) {
            if (t.labelled != t.action)
                fail("target " + std::to_string(t.action) + " is labelled " + label(t.labelled));
            for (const auto& c : t.states) {
                check_counterfactual("target", c), ++n;
                if (c.action != t.action)
                    fail("target " + label(t.action) + ": " + state(c.state) + " is listed with " + label(c.action));
                if (t.distance && c.distance != *t.distance)
                    fail("target " + label(t.action) + ": " + state(c.state) + " is not at its distance");
            }
            if (t.status == TargetStatus::found && !t.distance)
                fail("target " + label(t.action) + ": found without a distance");
        }
        holds("labels, distances and changes agree with the states (" + std::to_string(n) + " listed)");
    }

    void check_seed() {
        if (!valid(r_.seed)) fail("seed " + state(r_.seed) + ": not a valid state of the spec");
        const ActionId a = action(r_.seed);
        if (a != r_.seed_action)
            fail("seed " + state(r_.seed) + ": takes " + label(a) + ", not " + label(r_.seed_action));
        holds("seed " + state(r_.seed) + " takes " + label(a));
        check_margin();
    }

    // The seed's margin, asked of the policy's scores again: the same numbers give the same margin exactly.
    void check_margin() {
        if (!r_.margin) return;
        const auto m = decision_margin(policy_, spec_, r_.seed, r_.seed_action);
        if (!m) {
            result_.unchecked.push_back("the seed's margin (the policy gives no scores)");
            return;
        }
        if (m->margin != r_.margin->margin || m->tied != r_.margin->tied)
            fail("seed: margin " + number(r_.margin->margin) + ", but the policy's scores give " + number(m->margin) +
                 (m->tied.empty() ? "" : " (a tie)"));
        holds("seed: " + label(r_.seed_action) + " wins by " + number(m->margin) +
              (m->tied.empty() ? "" : " (an exact tie)"));
    }
    static std::string number(double v) {
        std::ostringstream out;
        out << std::setprecision(17) << v;
        return out.str();
    }

    // A region given as boxes (the bounds engine's): each box proved again to
    // take the seed's action, by the policy's own bounds (Policy::box_action)
    // or, for a box of at most kBoxAskedStates, by asking its every state.
    void check_boxes() {
        constexpr std::uint64_t kBoxAskedStates = 4096;
        bool has_seed = false;
        for (const Box& b : *r_.region_boxes) {
            has_seed = has_seed || contains(b, seed_pos_);
            if (policy_.box_action(b, 0) == r_.seed_action) continue;
            const std::string where = "region.boxes: the box " + state(state_index(space_, b.lo)) + " to " +
                                      state(state_index(space_, b.hi));
            if (box_size(b) > kBoxAskedStates)
                fail(where + " is not proved to take " + label(r_.seed_action) + " by the policy's bounds");
            std::vector<StateIndex> states;
            for_each_state(space_, b, [&](StateIndex s) { states.push_back(s); });
            ask(states);
            for (StateIndex s : states)
                if (action(s) != r_.seed_action)
                    fail(where + " holds " + state(s) + ", which takes " + label(action(s)));
        }
        if (!has_seed) fail("region: the seed is not in it");
        holds("region: " + std::to_string(r_.region_size) + " states in " + std::to_string(r_.region_boxes->size()) +
              " boxes, each proved to take " + label(r_.seed_action));
        result_.unchecked.push_back(
            "that the region's boxes are connected and closed, and its boundary complete (region.boxes)");
    }

    void check_region() {
        region_.insert(r_.region->begin(), r_.region->end());
        if (!region_.count(r_.seed)) fail("region: the seed is not in it");
        ask(*r_.region);
        for (StateIndex s : *r_.region) {
            if (!valid(s)) fail("region: " + state(s) + " is not a valid state");
            if (action(s) != r_.seed_action)
                fail("region: " + state(s) + " takes " + label(action(s)) + ", not " + label(r_.seed_action));
        }
        // Connected: every listed state reached from the seed through listed states.
        std::unordered_set<StateIndex> reached{r_.seed};
        std::vector<StateIndex> frontier{r_.seed};
        while (!frontier.empty()) {
            const StateIndex s = frontier.back();
            frontier.pop_back();
            for_each_neighbour(space_, s, [&](StateIndex t, std::size_t, std::uint64_t, std::uint64_t) {
                if (region_.count(t) && reached.insert(t).second) frontier.push_back(t);
            });
        }
        if (reached.size() != region_.size())
            for (StateIndex s : *r_.region)
                if (!reached.count(s)) fail("region: " + state(s) + " is not connected to the seed through the region");
        holds("region: " + std::to_string(region_.size()) + " valid states taking " + label(r_.seed_action) +
              ", connected to the seed");
    }

    // The valid neighbours of the region outside it, with their actions.
    void find_boundary() {
        std::vector<StateIndex> outside;
        for (StateIndex s : *r_.region)
            for_each_neighbour(space_, s, [&](StateIndex t, std::size_t, std::uint64_t, std::uint64_t) {
                if (!region_.count(t) && valid(t)) outside.push_back(t);
            });
        ask(outside);
        for (StateIndex t : outside) neighbours_[t] = action(t);
    }

    void check_region_closed() {
        if (!r_.complete.region) return;
        for (const auto& [t, a] : neighbours_)
            if (a == r_.seed_action)
                fail("complete.region: " + state(t) + " takes " + label(a) +
                     " and neighbours the region, but is not in it");
        holds("complete.region: none of the " + std::to_string(neighbours_.size()) +
              " valid neighbours outside the region takes " + label(r_.seed_action));
    }

    void check_listed(const char* list, const StoredCounterfactual& c, bool adjacent) {
        const std::string where = std::string(list) + " " + state(c.state);
        if (!valid(c.state)) fail(where + ": not a valid state");
        const ActionId a = action(c.state);
        if (a != c.action) fail(where + ": takes " + label(a) + ", not " + label(c.action));
        if (a == r_.seed_action) fail(where + ": takes the seed action " + label(a));
        if (adjacent && r_.region && !neighbours_.count(c.state)) fail(where + ": is not adjacent to the region");
        if (adjacent && r_.region_boxes && !next_to_boxes(c.state)) fail(where + ": is not adjacent to the region");
    }

    // Whether a state outside a region given as boxes has a neighbour in one.
    bool next_to_boxes(StateIndex t) const {
        const auto in_boxes = [&](StateIndex s) {
            const Positions p = positions_of(space_, s);
            return std::any_of(r_.region_boxes->begin(), r_.region_boxes->end(),
                               [&](const Box& b) { return contains(b, p); });
        };
        if (in_boxes(t)) return false;
        bool next = false;
        for_each_neighbour(space_, t, [&](StateIndex s, std::size_t, std::uint64_t, std::uint64_t) {
            next = next || in_boxes(s);
        });
        return next;
    }

    void check_boundary() {
        if (!r_.boundary) {
            if (r_.region && r_.complete.boundary && r_.boundary_size != neighbours_.size())
                fail("complete.boundary: boundary_size " + std::to_string(r_.boundary_size) + ", but the region has " +
                     std::to_string(neighbours_.size()) + " valid neighbours outside it");
            result_.unchecked.push_back("the boundary states (the report does not list them)");
            return;
        }
        std::vector<StateIndex> listed;
        for (const auto& c : *r_.boundary) listed.push_back(c.state);
        ask(listed);
        for (const auto& c : *r_.boundary) check_listed("boundary", c, true);
        holds("boundary: " + std::to_string(r_.boundary->size()) +
              " valid states adjacent to the region, taking their listed, other actions");
        if (!r_.complete.boundary || !r_.region) return;
        const std::unordered_set<StateIndex> set(listed.begin(), listed.end());
        for (const auto& [t, a] : neighbours_)
            if (!set.count(t))
                fail("complete.boundary: " + state(t) + " neighbours the region, takes " + label(a) +
                     ", and is not listed");
        if (set.size() != listed.size()) fail("boundary: a state is listed twice");
        holds("complete.boundary: the boundary is every valid neighbour outside the region (" +
              std::to_string(set.size()) + ")");
    }

    void check_minimal() {
        std::vector<StateIndex> listed;
        for (const auto& c : r_.minimal) listed.push_back(c.state);
        ask(listed);
        const bool adjacent = r_.cf_search.value_or(CfSearch::region) == CfSearch::region;
        for (const auto& c : r_.minimal) check_listed("minimal", c, adjacent);
        if (!r_.minimal.empty())
            holds("minimal: " + std::to_string(r_.minimal.size()) + " valid states taking their listed, other actions");
    }

    // Every state of the seed's slice (frozen factors held) with d(seed, s) <= radius.
    template <class Visit>
    void for_each_in_ball(Distance radius, Visit&& visit) const {
        Positions pos = seed_pos_;
        auto step = [&](auto&& self, std::size_t j, Distance d) -> void {
            if (j == space_.factors.size()) {
                visit(state_index(space_, pos), d);
                return;
            }
            const Factor& f = space_.factors[j];
            if (!perturbable(f)) return self(self, j + 1, d);
            for (std::uint64_t p = 0; p < f.size; ++p) {
                const Distance dj = factor_distance(space_, j, seed_pos_[j], p);
                if (d + dj > radius) continue;
                pos[j] = p;
                self(self, j + 1, d + dj);
            }
            pos[j] = seed_pos_[j];
        };
        step(step, 0, 0);
    }

    // The valid states of the ball d <= radius whose action `wanted` accepts. The
    // ball is streamed to the policy in chunks and only the matches are kept, so a
    // ball of any size (the whole slice, for proven_absent) needs bounded memory.
    template <class Wanted>
    std::vector<std::pair<StateIndex, Distance>> taking(Distance radius, Wanted&& wanted) {
        constexpr std::size_t kChunk = 4096;
        std::vector<std::pair<StateIndex, Distance>> out, chunk;
        std::vector<StateIndex> states;
        std::vector<ActionId> actions;
        auto flush = [&] {
            states.clear();
            for (const auto& [s, d] : chunk) states.push_back(s);
            actions.assign(states.size(), 0);
            policy_.act(states, actions);
            streamed_ += states.size();
            for (std::size_t i = 0; i < chunk.size(); ++i)
                if (wanted(actions[i])) {
                    out.push_back(chunk[i]);
                    answers_[chunk[i].first] = actions[i];
                }
            chunk.clear();
        };
        for_each_in_ball(radius, [&](StateIndex s, Distance d) {
            if (!valid(s)) return;
            chunk.emplace_back(s, d);
            if (chunk.size() == kChunk) flush();
        });
        flush();
        return out;
    }

    // Metric semantics: rho is the smallest distance of a valid state taking another action.
    bool metric_claim() const {
        return r_.cf_search == CfSearch::ball || r_.metric_minimal.value_or(false) || !r_.nearest_invalid ||
               (r_.rho && *r_.nearest_invalid >= *r_.rho);
    }

    void check_radius() {
        const auto other = [&](ActionId a) { return a != r_.seed_action; };
        if (r_.status == CounterfactualStatus::proven_absent) return check_absent();
        if (!r_.complete.radius || !r_.rho) return;
        const Distance rho = *r_.rho;
        if (metric_claim()) {
            const auto found = taking(rho, other);
            for (const auto& [s, d] : found)
                if (d < rho)
                    fail("complete.radius: " + state(s) + " takes " + label(action(s)) + " at distance " +
                         std::to_string(d) + " < rho = " + std::to_string(rho));
            holds("complete.radius: no valid state nearer than rho = " + std::to_string(rho) + " takes another action");
            if (r_.complete.tied_minima) check_ties(found, "tied_minima", r_.minimal, r_.minimal_count);
            return;
        }
        if (!r_.region || !r_.complete.region) {
            result_.unchecked.push_back("rho (an invalid state lies nearer; the full region is needed to check it)");
            return;
        }
        std::vector<std::pair<StateIndex, Distance>> at;
        for (const auto& [t, a] : neighbours_) {
            const Distance d = distance(space_, r_.seed, t);
            if (d < rho)
                fail("complete.radius: boundary state " + state(t) + " at distance " + std::to_string(d) +
                     " < rho = " + std::to_string(rho));
            at.emplace_back(t, d);
        }
        holds("complete.radius: no boundary state nearer than rho = " + std::to_string(rho));
        if (r_.complete.tied_minima) check_ties(at, "tied_minima", r_.minimal, r_.minimal_count);
    }

    // `found` (states with their distances) at exactly `at` equals `listed`.
    // A list cut short (count > listed) is checked as: each listed state is one
    // of them, and there are `count`.
    void check_ties(const std::vector<std::pair<StateIndex, Distance>>& found, const std::string& what,
                    const std::vector<StoredCounterfactual>& listed, std::uint64_t count,
                    std::optional<Distance> at = std::nullopt) {
        const Distance d = at.value_or(*r_.rho);
        std::unordered_set<StateIndex> expected, given;
        for (const auto& [s, ds] : found)
            if (ds == d) expected.insert(s);
        for (const auto& c : listed) given.insert(c.state);
        if (count > listed.size()) {
            if (expected.size() != count)
                fail(what + ": " + std::to_string(expected.size()) + " states at distance " + std::to_string(d) +
                     ", the report counts " + std::to_string(count));
        } else {
            for (StateIndex s : expected)
                if (!given.count(s))
                    fail(what + ": " + state(s) + " takes " + label(action(s)) + " at distance " + std::to_string(d) +
                         " and is not listed");
        }
        for (StateIndex s : given)
            if (!expected.count(s))
                fail(what + ": " + state(s) + " is listed but is not at distance " + std::to_string(d));
        holds(what + ": the " + std::to_string(expected.size()) + " states at distance " + std::to_string(d) +
              (count > listed.size() ? " are counted, the " + std::to_string(listed.size()) + " listed among them"
                                     : " are all listed"));
    }

    // No valid state reachable (region semantics) or of the slice (metric) takes another action.
    void check_absent() {
        if (r_.region && r_.complete.region && !metric_claim()) {
            if (!neighbours_.empty())
                fail("proven_absent: " + state(neighbours_.begin()->first) +
                     " neighbours the region and takes another action");
            holds("proven_absent: the region has no valid neighbour outside it");
            return;
        }
        const auto found = taking(~Distance{0}, [&](ActionId a) { return a != r_.seed_action; });
        if (!found.empty())
            fail("proven_absent: " + state(found.front().first) + " takes " + label(action(found.front().first)));
        holds("proven_absent: every valid state of the seed's slice takes " + label(r_.seed_action));
    }

    void check_targets() {
        for (const StoredTarget& t : r_.targets) {
            const std::string name = "target " + label(t.action);
            std::vector<StateIndex> listed;
            for (const auto& c : t.states) listed.push_back(c.state);
            ask(listed);
            for (const auto& c : t.states) {
                if (!valid(c.state)) fail(name + ": " + state(c.state) + " is not a valid state");
                if (action(c.state) != t.action)
                    fail(name + ": " + state(c.state) + " takes " + label(action(c.state)));
            }
            const auto takes = [&](ActionId a) { return a == t.action; };
            if (t.status == TargetStatus::found) {
                const auto found = taking(*t.distance, takes);
                for (const auto& [s, d] : found)
                    if (d < *t.distance)
                        fail(name + ": " + state(s) + " takes it at distance " + std::to_string(d) + " < " +
                             std::to_string(*t.distance));
                holds(name + ": no valid state nearer than " + std::to_string(*t.distance) + " takes it");
                check_ties(found, name, t.states, t.count, t.distance);
            } else if (t.status == TargetStatus::proven_absent) {
                const auto found = taking(~Distance{0}, takes);
                if (!found.empty()) fail(name + ": proven_absent, but " + state(found.front().first) + " takes it");
                holds(name + ": no valid state of the seed's slice takes it");
            }
        }
    }

    const Spec& spec_;
    const Space& space_;
    Policy& policy_;
    const StoredReport& r_;
    const std::unique_ptr<StateFilter> validity_;
    const Positions seed_pos_;
    std::unordered_map<StateIndex, ActionId> answers_;  // the listed states and their neighbours
    std::uint64_t streamed_ = 0;                        // answers for the balls, not kept
    std::unordered_set<StateIndex> region_;
    std::unordered_map<StateIndex, ActionId> neighbours_;  // valid, outside the region
    VerifyResult result_;
};

}  // namespace

namespace {

std::string backend_of(const std::vector<PolicySetting>& settings) {
    for (const PolicySetting& s : settings)
        if (s.key == "backend") return s.value;
    return "";
}

}  // namespace

VerifyResult verify_report(const Spec& spec, Policy& policy, const StoredReport& report) {
    VerifyResult r = Verifier(spec, policy, report).run();
    // A network checked on another runtime than the report's: margins differ in their last digits.
    const std::string checked_on = backend_of(policy.settings());
    const std::string written_on = backend_of(report.policy_settings).empty() ? "opencv" : backend_of(report.policy_settings);
    if (!r.holds && !checked_on.empty() && checked_on != written_on)
        r.false_claim += " (the report's network ran on " + written_on + ", this check on " + checked_on +
                         ", whose sums differ in the last digits: check on the report's runtime, backend auto)";
    // What it says is printed for a person: labels from the spec, shown without terminal escapes.
    for (std::string& line : r.checked) line = utf8::printable(line);
    for (std::string& line : r.unchecked) line = utf8::printable(line);
    r.false_claim = utf8::printable(r.false_claim);
    return r;
}

}  // namespace rrcf

namespace rrcf {

PolicyOptions options_to_reproduce(const StoredReport& report, PolicyOptions options) {
    if (options.backend != Backend::automatic) return options;
    options.backend = Backend::opencv;
    for (const PolicySetting& s : report.policy_settings)
        if (s.key == "backend")
            if (const auto named = from_name<Backend>(s.value)) options.backend = *named;
    return options;
}

}  // namespace rrcf
