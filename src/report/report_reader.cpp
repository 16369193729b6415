// The validating reader of rrcf.report/1: one function per section, each
// checking what it reads against the spec.
#include "rrcf/report_reader.hpp"

#include <algorithm>
#include <sstream>

#include "report/json_field.hpp"
#include "rrcf/clear_winner.hpp"
#include "rrcf/error.hpp"

namespace rrcf {

namespace {

const char* const kReportHint = "give a report written by rrcf explain or rrcf batch, with the spec it was made with";

// The largest distance two states of the space can have: bigger distances are damage.
Distance diameter(const Space& space) {
    Distance d = 0;
    for (std::size_t j = 0; j < space.factors.size(); ++j) {
        const std::uint64_t n = space.factors[j].size;
        d += factor_distance(space, j, 0, space.metric_kinds[j] == FactorKind::cyclic ? n / 2 : n - 1);
    }
    return d;
}

class SectionReader {
public:
    explicit SectionReader(const Spec& spec) : spec_(spec), space_(spec.space), diameter_(diameter(spec.space)) {}

    std::uint64_t value(const Field& f, std::size_t j) const {
        const Factor& factor = space_.factors[j];
        if (!factor.labels.empty()) {
            if (f.is_string()) {
                const std::string label = f.string();
                for (std::size_t p = 0; p < factor.labels.size(); ++p)
                    if (factor.labels[p] == label) return p;
            }
            f.fail("'" + f.json().dump() + "' is not a value of factor '" + factor.name + "'");
        }
        if (!f.json().is_number_integer()) f.fail("a value of factor '" + factor.name + "' must be an integer");
        const std::int64_t lo = factor.kind == FactorKind::numeric ? factor.lo : 0;
        const std::int64_t v = f.integer();
        const std::uint64_t p = static_cast<std::uint64_t>(v) - static_cast<std::uint64_t>(lo);
        if (v < lo || p >= factor.size)
            f.fail(std::to_string(v) + " is outside the domain of factor '" + factor.name + "'");
        return p;
    }

    StateIndex state(const Field& f) const {
        if (f.size() != space_.factors.size())
            f.fail("a state of " + std::to_string(f.size()) + " values; the spec has " +
                   std::to_string(space_.factors.size()) + " factors");
        Positions p(space_.factors.size());
        for (std::size_t j = 0; j < p.size(); ++j) p[j] = value(f[j], j);
        return state_index(space_, p);
    }

    // A state with its `index`, which must agree.
    StateIndex indexed_state(const Field& object) const {
        const StateIndex s = state(object.at("state"));
        const Field index = object.at("index");
        if (index.count() != s)
            index.fail("index " + std::to_string(index.count()) + " is not that of the state (" + std::to_string(s) +
                       ")");
        return s;
    }

    ActionId action(const Field& object) const {
        const Field a = object.at("action");
        const std::uint64_t id = a.count();
        if (id >= spec_.actions.size())
            a.fail(std::to_string(id) + " is not an action of the spec (0.." +
                   std::to_string(spec_.actions.size() - 1) + ")");
        return static_cast<ActionId>(id);
    }
    ActionId labelled(const Field& object) const { return action_named(object.at("action_label")); }
    ActionId action_named(const Field& label) const {
        const std::string text = label.string();
        for (std::size_t a = 0; a < spec_.actions.size(); ++a)
            if (spec_.actions[a] == text) return static_cast<ActionId>(a);
        label.fail("'" + text + "' is not an action of the spec");
    }

    // seed.margin and seed.tied_with (later writers; null for a policy without scores):
    // the chosen action is the argmax, so the margin is >= 0, 0 exactly on a tie,
    // and the tied actions come after it (the argmax takes the first).
    std::optional<DecisionMargin> margin(const Field& seed, ActionId chosen) const {
        const auto m = seed.optional("margin");
        const auto tied = seed.optional("tied_with");
        if (!m || m->is_null()) {
            if (tied && !tied->is_null()) tied->fail("a tie without a margin");
            return std::nullopt;
        }
        if (!tied || tied->is_null()) m->fail("a margin without tied_with");
        DecisionMargin out{m->number(), {}};
        if (out.margin < 0) m->fail("a negative margin: the action taken is the highest score's");
        for (const Field& t : tied->items()) {
            const ActionId a = action_named(t);
            if (a <= chosen || (!out.tied.empty() && a <= out.tied.back()))
                t.fail("tied actions follow the one taken, in order");
            out.tied.push_back(a);
        }
        if ((out.margin == 0) != !out.tied.empty())
            m->fail(out.margin == 0 ? "a margin of 0 with no tied action" : "tied actions with a margin above 0");
        return out;
    }

    Distance distance(const Field& f) const {
        const Distance d = f.count();
        if (d > diameter_)
            f.fail(std::to_string(d) + " is beyond the largest distance of the space (" + std::to_string(diameter_) +
                   ")");
        return d;
    }
    std::optional<Distance> distance_or_null(const Field& f) const {
        if (f.is_null()) return std::nullopt;
        return distance(f);
    }

    std::size_t factor_named(const Field& f) const {
        const std::string name = f.string();
        for (std::size_t j = 0; j < space_.factors.size(); ++j)
            if (space_.factors[j].name == name) return j;
        f.fail("'" + name + "' is not a factor of the spec");
    }

    StoredCounterfactual counterfactual(const Field& f) const {
        StoredCounterfactual c;
        c.state = indexed_state(f);
        c.action = action(f);
        c.labelled = labelled(f);
        c.distance = distance(f.at("distance"));
        for (const Field& change : f.at("changes").items()) {
            const std::size_t j = factor_named(change.at("factor"));
            c.changes.push_back({j, value(change.at("from"), j), value(change.at("to"), j)});
        }
        return c;
    }
    std::vector<StoredCounterfactual> counterfactuals(const Field& list) const {
        std::vector<StoredCounterfactual> out;
        for (const Field& f : list.items()) out.push_back(counterfactual(f));
        return out;
    }

    const Space& space() const { return space_; }

private:
    const Spec& spec_;
    const Space& space_;
    Distance diameter_;
};

void read_header(const Field& r, StoredReport& out) {
    out.tool_version = r.at("tool").at("version").string();
    const Field policy = r.at("policy");
    out.policy = {policy.at("path").string(), policy.at("format").string(), policy.at("sha256").string()};
    if (const auto settings = policy.optional("settings"))
        for (const Field& s : settings->items())
            out.policy_settings.push_back(
                {s.at("key").string(), s.at("value").string(), s.at("from").named<SettingSource>()});
    out.mode = r.at("mode").named<Mode>();
    const Field limits = r.at("limits");
    out.max_distance = limits.at("max_distance").count_or_null();
    out.max_expanded = limits.at("max_expanded").count_or_null();
    out.max_policy_queries = limits.at("max_policy_queries").count_or_null();
    out.max_depth = limits.at("max_depth").count_or_null();
    const Field complete = r.at("complete");
    out.complete = {complete.at("region").boolean(), complete.at("boundary").boolean(), complete.at("radius").boolean(),
                    complete.at("tied_minima").boolean()};
    if (const Field stopped = r.at("stopped"); !stopped.is_null()) out.stopped = stopped.named<StopReason>();
}

// The report's spec section names the spec's actions and factors: a report
// made with another spec (or with --min-margin's no-clear-winner action) is
// refused, not read against the wrong labels.
void check_spec_section(const Spec& spec, const Field& r) {
    const Field s = r.at("spec");
    const Field actions = s.at("actions");
    if (actions.strings() != spec.actions) {
        const auto listed = actions.strings();
        const bool margin = !listed.empty() && listed.back() == kNoClearWinner && spec.actions.size() + 1 == listed.size();
        actions.fail(margin ? "the report was made with --min-margin (its actions end with no-clear-winner); give the same --min-margin"
                            : "the report's actions are not the spec's; give the spec the report was made with");
    }
    const auto factors = s.at("factors").items();
    bool same = factors.size() == spec.space.factors.size();
    for (std::size_t j = 0; same && j < factors.size(); ++j)
        same = factors[j].at("name").string() == spec.space.factors[j].name;
    if (!same) s.at("factors").fail("the report's factors are not the spec's; give the spec the report was made with");
}

// Each box by its corners, lo <= hi in every factor; ordered by their lowest
// states, disjoint (checked pair by pair up to kBoxesPaired), and as many
// states in all as region.size.
void read_boxes(const SectionReader& in, const Field& list, StoredReport& out) {
    constexpr std::size_t kBoxesPaired = 4096;
    const Space& space = in.space();
    std::vector<Box> boxes;
    std::uint64_t total = 0;
    for (const Field& item : list.items()) {
        Box b{positions_of(space, in.state(item.at("lo"))), positions_of(space, in.state(item.at("hi")))};
        for (std::size_t j = 0; j < b.lo.size(); ++j)
            if (b.lo[j] > b.hi[j]) item.fail("a box whose lo is past its hi in factor " + space.factors[j].name);
        if (!boxes.empty() && state_index(space, boxes.back().lo) >= state_index(space, b.lo))
            item.fail("boxes out of order (each after the one with the lower first state)");
        total += box_size(b);  // each at most the space: no overflow before the check
        if (total > space.size) item.fail("more states in the boxes than the space has");
        boxes.push_back(std::move(b));
    }
    if (boxes.size() <= kBoxesPaired)
        for (std::size_t i = 0; i < boxes.size(); ++i)
            for (std::size_t k = i + 1; k < boxes.size(); ++k)
                if (intersects(boxes[i], boxes[k])) list.fail("two boxes overlap");
    if (total != out.region_size)
        list.fail(std::to_string(total) + " states in the boxes, region.size says " + std::to_string(out.region_size));
    out.region_boxes = std::move(boxes);
}

void read_region(const SectionReader& in, const Field& r, StoredReport& out) {
    const Field region = r.at("region");
    out.region_size = region.at("size").count();
    if (out.region_size > in.space().size)
        region.at("size").fail(std::to_string(out.region_size) + " states; the space has " +
                               std::to_string(in.space().size));
    if (const auto boxes = region.optional("boxes")) read_boxes(in, *boxes, out);
    const Field states = region.at("states");
    if (states.is_null()) return;
    if (out.region_boxes) states.fail("a region given as boxes lists no states");
    std::vector<StateIndex> list;
    list.reserve(states.size());
    for (const Field& s : states.items()) list.push_back(in.state(s));
    out.region = std::move(list);
}

// A list's total beside it: at least the states listed; absent in older
// reports. A list shorter than its total must say it was cut at a bound
// (`limit_key`, the number listed): a list that lost an entry is damage, not a listing.
std::uint64_t listed_count(const Field& section, const char* key, const char* limit_key, std::size_t listed) {
    const auto count = section.optional(key);
    if (!count) return listed;
    const std::uint64_t n = count->count();
    if (n < listed) count->fail(std::to_string(n) + ", fewer than the " + std::to_string(listed) + " states listed");
    const auto limit = section.optional(limit_key);
    if (limit && limit->count() != listed)
        limit->fail(std::to_string(limit->count()) + ", but " + std::to_string(listed) + " states are listed");
    if (n > listed && !limit)
        count->fail(std::to_string(n) + " with " + std::to_string(listed) + " states listed, and no " +
                    std::string(limit_key) + " saying the list was bounded (an entry was lost?)");
    return n;
}

void read_counterfactuals(const SectionReader& in, const Field& r, StoredReport& out) {
    const Field cf = r.at("counterfactuals");
    if (const auto search = cf.optional("search")) out.cf_search = search->named<CfSearch>();
    out.status = cf.at("status").named<CounterfactualStatus>();
    out.rho = in.distance_or_null(cf.at("rho"));
    if (const auto mm = cf.optional("metric_minimal")) out.metric_minimal = mm->boolean();
    if (const auto ni = cf.optional("nearest_invalid")) out.nearest_invalid = in.distance_or_null(*ni);
    out.minimal = in.counterfactuals(cf.at("minimal"));
    out.minimal_count = listed_count(cf, "minimal_count", "minimal_listed_limit", out.minimal.size());
    out.boundary_size = cf.at("boundary_size").count();
    if (const Field boundary = cf.at("boundary"); !boundary.is_null()) {
        out.boundary = in.counterfactuals(boundary);
    }
}

void read_targets(const SectionReader& in, const Field& r, StoredReport& out) {
    const auto targets = r.optional("targets");
    if (!targets) return;
    for (const Field& t : targets->items()) {
        StoredTarget target;
        target.action = in.action(t);
        target.labelled = in.labelled(t);
        target.status = t.at("status").named<TargetStatus>();
        target.distance = in.distance_or_null(t.at("distance"));
        target.states = in.counterfactuals(t.at("states"));
        target.count = listed_count(t, "count", "listed_limit", target.states.size());
        out.targets.push_back(std::move(target));
    }
}

void read_stats(const Field& r, StoredReport& out) {
    if (const auto notes = r.optional("notes")) out.notes = notes->strings();
    const Field stats = r.at("stats");
    out.stats.visited = stats.at("visited").count();
    out.stats.opened = stats.at("opened").count();
    out.stats.policy_queries = stats.at("policy_queries").count();
    out.stats.elapsed_s = stats.at("elapsed_s").number();
    if (const auto f = stats.optional("load_s")) out.stats.load_s = f->number();
    if (const auto f = stats.optional("materialize_s")) out.stats.materialize_s = f->number();
    if (const auto walk = stats.optional("walk"); walk && !walk->is_null()) {
        WalkStats w;
        w.opened = walk->at("opened").count();
        w.policy_queries = walk->at("policy_queries").count();
        w.invalid = walk->at("invalid").count();
        w.elapsed_s = walk->at("elapsed_s").number();
        if (const Field stopped = walk->at("stopped"); !stopped.is_null()) w.stopped = stopped.named<StopReason>();
        out.walk = w;
    }
}

std::string yaml_text(const Field& f) { return f.json().dump(); }  // JSON scalars and lists are YAML flow

}  // namespace

StoredReport read_report(const std::string& text, const Spec& spec, const std::string& source) {
    const JsonDocument doc{source, kReportHint};
    const Json root = Field::parse(text, source, kReportHint);
    const Field r(root, "", doc);
    r.expect_schema("rrcf.report/1", "report");
    StoredReport out;
    const SectionReader in(spec);
    read_header(r, out);
    check_spec_section(spec, r);
    const Field seed = r.at("seed");
    out.seed = in.indexed_state(seed);
    out.seed_action = in.action(seed);
    out.seed_labelled = in.labelled(seed);
    out.margin = in.margin(seed, out.seed_action);
    read_region(in, r, out);
    read_counterfactuals(in, r, out);
    read_targets(in, r, out);
    read_stats(r, out);
    return out;
}

Spec spec_from_report(const std::string& text, const std::string& source) {
    const JsonDocument doc{source, kReportHint};
    const Json root = Field::parse(text, source, kReportHint);
    const Field r(root, "", doc);
    r.expect_schema("rrcf.report/1", "report");
    const Field s = r.at("spec");
    std::ostringstream yaml;
    yaml << "name: " << yaml_text(s.at("name")) << "\nfactors:\n";
    for (const Field& f : s.at("factors").items()) {
        yaml << "  - {name: " << yaml_text(f.at("name")) << ", kind: " << yaml_text(f.at("kind"));
        for (const char* key : {"range", "values", "size", "weight", "frozen"})
            if (const auto v = f.optional(key)) yaml << ", " << key << ": " << yaml_text(*v);
        yaml << "}\n";
    }
    yaml << "actions: " << yaml_text(s.at("actions")) << "\ndistance: " << yaml_text(s.at("distance")) << "\n";
    for (const char* key : {"constraints", "forbid", "render"})
        if (const auto v = s.optional(key)) yaml << key << ": " << yaml_text(*v) << "\n";
    try {
        return parse_spec(yaml.str(), source);
    } catch (const Error& e) {  // its lines are those of the text built here, not of the report
        throw Error(source, "spec section: " + e.message(), kReportHint);
    }
}

}  // namespace rrcf
