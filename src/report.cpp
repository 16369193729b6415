#include "rrcf/report.hpp"

#include <nlohmann/json.hpp>

#include <sstream>

#include "rrcf/version.hpp"

namespace rrcf {

namespace {

using Json = nlohmann::ordered_json;

Json value_json(const Factor& f, std::uint64_t p) {
    if (!f.labels.empty()) return f.labels[p];
    if (f.kind == FactorKind::numeric) return f.lo + static_cast<std::int64_t>(p);
    return p;
}

Json state_json(const Space& space, StateIndex s) {
    Json a = Json::array();
    for (std::size_t j = 0; j < space.factors.size(); ++j) a.push_back(value_json(space.factors[j], position(space, s, j)));
    return a;
}

Json optional_json(const std::optional<std::uint64_t>& v) { return v ? Json(*v) : Json(nullptr); }

Json spec_json(const Spec& spec) {
    Json factors = Json::array();
    for (const Factor& f : spec.space.factors) {
        Json j;
        j["name"] = f.name;
        j["kind"] = to_string(f.kind);
        if (f.kind == FactorKind::numeric) j["range"] = {f.lo, f.lo + static_cast<std::int64_t>(f.size - 1)};
        else if (!f.labels.empty()) j["values"] = f.labels;
        else j["size"] = f.size;
        j["weight"] = f.weight;
        j["frozen"] = f.frozen;
        factors.push_back(j);
    }
    Json j;
    j["name"] = spec.name;
    j["factors"] = factors;
    j["actions"] = spec.actions;
    j["distance"] = to_string(spec.space.metric);
    j["states"] = spec.space.size;
    return j;
}

Json counterfactual_json(const Spec& spec, StateIndex seed, const Counterfactual& c) {
    const Space& space = spec.space;
    Json changes = Json::array();
    for (std::size_t j = 0; j < space.factors.size(); ++j) {
        const std::uint64_t from = position(space, seed, j), to = position(space, c.state, j);
        if (from == to) continue;
        Json ch;
        ch["factor"] = space.factors[j].name;
        ch["from"] = value_json(space.factors[j], from);
        ch["to"] = value_json(space.factors[j], to);
        changes.push_back(ch);
    }
    Json j;
    j["state"] = state_json(space, c.state);
    j["index"] = c.state;
    j["action"] = c.action;
    j["action_label"] = spec.actions.at(static_cast<std::size_t>(c.action));
    j["distance"] = c.distance;
    j["changes"] = changes;
    return j;
}

// Pretty-printing for diffs: arrays of scalars and the short objects inside
// arrays stay on one line, so each state and each counterfactual is one line.
std::string compact(const Json& j) {
    if (j.is_object()) {
        std::string s = "{";
        for (const auto& [key, value] : j.items()) s += (s.size() > 1 ? ", " : "") + Json(key).dump() + ": " + compact(value);
        return s + "}";
    }
    if (j.is_array()) {
        std::string s = "[";
        for (const Json& v : j) s += (s.size() > 1 ? "," : "") + compact(v);
        return s + "]";
    }
    return j.dump();
}

void emit(std::ostringstream& out, const Json& j, int indent, bool in_array = false) {
    if (in_array && j.is_object()) {
        const std::string line = compact(j);
        if (line.size() <= 240) { out << line; return; }
    }
    const std::string pad(static_cast<std::size_t>(indent) * 2, ' ');
    const std::string inner(static_cast<std::size_t>(indent + 1) * 2, ' ');
    if (j.is_object()) {
        if (j.empty()) { out << "{}"; return; }
        out << "{\n";
        bool first = true;
        for (const auto& [key, value] : j.items()) {
            if (!first) out << ",\n";
            first = false;
            out << inner << Json(key).dump() << ": ";
            emit(out, value, indent + 1);
        }
        out << "\n" << pad << "}";
    } else if (j.is_array()) {
        bool scalars = true;
        for (const Json& v : j) scalars = scalars && v.is_primitive();
        if (j.empty() || scalars) { out << j.dump(); return; }
        out << "[\n";
        for (std::size_t i = 0; i < j.size(); ++i) {
            out << inner;
            emit(out, j[i], indent + 1, true);
            out << (i + 1 < j.size() ? ",\n" : "\n");
        }
        out << pad << "]";
    } else {
        out << j.dump();
    }
}

std::string label(const Spec& spec, ActionId a) { return spec.actions.at(static_cast<std::size_t>(a)); }

}  // namespace

std::string json_report(const ReportInput& in) {
    const Spec& spec = in.spec;
    const Explanation& ex = in.explanation;
    Json r;
    r["schema"] = "rrcf.report/1";
    r["tool"] = {{"name", "rrcf"}, {"version", kVersion}};
    r["spec"] = spec_json(spec);
    r["policy"] = {{"path", in.policy.path}, {"format", to_string(in.policy.format)}, {"sha256", in.policy.sha256}};
    r["mode"] = to_string(ex.mode);
    r["limits"] = {{"max_distance", optional_json(in.options.max_distance)},
                   {"max_expanded", optional_json(in.options.max_expanded)},
                   {"max_policy_queries", optional_json(in.options.max_policy_queries)},
                   {"max_depth", optional_json(in.options.max_depth)}};
    r["complete"] = {{"region", ex.complete.region},
                     {"boundary", ex.complete.boundary},
                     {"radius", ex.complete.radius},
                     {"tied_minima", ex.complete.tied_minima}};
    r["stopped"] = ex.stopped ? Json(*ex.stopped) : Json(nullptr);
    r["seed"] = {{"state", state_json(spec.space, ex.seed)},
                 {"index", ex.seed},
                 {"action", ex.seed_action},
                 {"action_label", label(spec, ex.seed_action)}};
    Json states = Json::array();
    for (StateIndex s : ex.region) states.push_back(state_json(spec.space, s));
    r["region"] = {{"size", ex.region.size()}, {"states", states}};
    Json minimal = Json::array(), boundary = Json::array();
    for (const Counterfactual& c : ex.minimal) minimal.push_back(counterfactual_json(spec, ex.seed, c));
    for (const Counterfactual& c : ex.boundary) boundary.push_back(counterfactual_json(spec, ex.seed, c));
    Json cf;
    cf["status"] = to_string(ex.status);
    cf["rho"] = ex.rho ? Json(*ex.rho) : Json(nullptr);
    cf["minimal"] = minimal;
    cf["boundary"] = boundary;
    r["counterfactuals"] = cf;
    r["stats"] = {{"visited", ex.stats.visited},
                  {"opened", ex.stats.opened},
                  {"policy_queries", ex.stats.policy_queries},
                  {"elapsed_s", ex.stats.elapsed_s}};
    std::ostringstream out;
    emit(out, r, 0);
    out << "\n";
    return out.str();
}

std::string csv_report(const ReportInput& in) {
    const Spec& spec = in.spec;
    const Space& space = spec.space;
    const Explanation& ex = in.explanation;
    std::ostringstream out;
    out << "role,index,distance,action,action_label";
    for (const Factor& f : space.factors) out << "," << f.name;
    out << "\n";
    auto row = [&](const char* role, StateIndex s, Distance d, ActionId a) {
        out << role << "," << s << "," << d << "," << a << "," << label(spec, a);
        for (std::size_t j = 0; j < space.factors.size(); ++j) out << "," << value_text(space.factors[j], position(space, s, j));
        out << "\n";
    };
    row("seed", ex.seed, 0, ex.seed_action);
    for (StateIndex s : ex.region) row("region", s, distance(space, ex.seed, s), ex.seed_action);
    for (const Counterfactual& c : ex.minimal) row("minimal", c.state, c.distance, c.action);
    for (const Counterfactual& c : ex.boundary) row("boundary", c.state, c.distance, c.action);
    return out.str();
}

std::string change_text(const Space& space, StateIndex seed, StateIndex state) {
    std::string out;
    for (std::size_t j = 0; j < space.factors.size(); ++j) {
        const std::uint64_t from = position(space, seed, j), to = position(space, state, j);
        if (from == to) continue;
        if (!out.empty()) out += ", ";
        out += space.factors[j].name + " " + value_text(space.factors[j], from) + "→" + value_text(space.factors[j], to);
    }
    return out;
}

std::string text_report(const ReportInput& in) {
    const Spec& spec = in.spec;
    const Explanation& ex = in.explanation;
    std::ostringstream out;
    out << label(spec, ex.seed_action) << " at " << state_text(spec.space, ex.seed) << "; region "
        << ex.region.size() << (ex.region.size() == 1 ? " state" : " states")
        << (ex.complete.region ? "" : " (partial)") << "; ";
    switch (ex.status) {
        case CounterfactualStatus::found:
            out << "ρ=" << *ex.rho << "; " << ex.minimal.size() << " minimal counterfactual"
                << (ex.minimal.size() == 1 ? "" : "s") << ":\n";
            break;
        case CounterfactualStatus::proven_absent:
            out << "no counterfactual: every state has this action\n";
            break;
        case CounterfactualStatus::unknown:
            out << "ρ " << (ex.rho ? "=" + std::to_string(*ex.rho) : std::string("unknown"));
            if (ex.stopped) out << " (stopped by " << *ex.stopped << ")";
            if (!ex.minimal.empty())
                out << "; nearest met so far at distance " << ex.minimal.front().distance << ", not certified:";
            out << "\n";
            break;
    }
    for (const Counterfactual& c : ex.minimal)
        out << "  " << change_text(spec.space, ex.seed, c.state) << " ⇒ " << label(spec, c.action) << "\n";
    out << "mode " << to_string(ex.mode) << "; " << ex.boundary.size() << " boundary counterfactuals; visited "
        << ex.stats.visited << ", opened " << ex.stats.opened << ", policy queries " << ex.stats.policy_queries << "\n";
    return out.str();
}

std::string write_report(ReportFormat format, const ReportInput& in) {
    switch (format) {
        case ReportFormat::json: return json_report(in);
        case ReportFormat::csv: return csv_report(in);
        case ReportFormat::text: return text_report(in);
    }
    return {};
}

}  // namespace rrcf
