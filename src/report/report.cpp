#include "rrcf/report.hpp"

#include <nlohmann/json.hpp>

#include <charconv>
#include <sstream>

#include "rrcf/output.hpp"
#include "rrcf/version.hpp"

namespace rrcf {

namespace {

using Json = nlohmann::ordered_json;

std::string label(const Spec& spec, ActionId a) { return spec.actions.at(static_cast<std::size_t>(a)); }

// Fast JSON text of states and counterfactuals: reports of large regions hold
// millions of them, so they are written directly rather than through a DOM.
class StateWriter {
public:
    explicit StateWriter(const Spec& spec) : spec_(spec) {
        for (const Factor& f : spec.space.factors) {
            std::vector<std::string> quoted;
            for (const std::string& l : f.labels) quoted.push_back(Json(l).dump());
            labels_.push_back(std::move(quoted));
            names_.push_back(Json(f.name).dump());
        }
        for (const std::string& a : spec.actions) actions_.push_back(Json(a).dump());
    }
    void value(std::string& out, std::size_t j, std::uint64_t p) const {
        const Factor& f = spec_.space.factors[j];
        if (!labels_[j].empty())
            out += labels_[j][p];
        else
            number(out,
                   f.kind == FactorKind::numeric ? f.lo + static_cast<std::int64_t>(p) : static_cast<std::int64_t>(p));
    }
    void state(std::string& out, StateIndex s) const {
        out += '[';
        for (std::size_t j = 0; j < spec_.space.factors.size(); ++j) {
            if (j) out += ',';
            value(out, j, position(spec_.space, s, j));
        }
        out += ']';
    }
    void counterfactual(std::string& out, StateIndex seed, const Counterfactual& c) const {
        out += "{\"state\": ";
        state(out, c.state);
        out += ", \"index\": ";
        number(out, static_cast<std::int64_t>(c.state));
        out += ", \"action\": ";
        number(out, c.action);
        out += ", \"action_label\": ";
        out += actions_[static_cast<std::size_t>(c.action)];
        out += ", \"distance\": ";
        number(out, static_cast<std::int64_t>(c.distance));
        out += ", \"changes\": [";
        bool first = true;
        for (std::size_t j = 0; j < spec_.space.factors.size(); ++j) {
            const std::uint64_t from = position(spec_.space, seed, j), to = position(spec_.space, c.state, j);
            if (from == to) continue;
            out += first ? "{\"factor\": " : ",{\"factor\": ";
            first = false;
            out += names_[j];
            out += ", \"from\": ";
            value(out, j, from);
            out += ", \"to\": ";
            value(out, j, to);
            out += '}';
        }
        out += "]}";
    }
    static void number(std::string& out, std::int64_t v) {
        char buf[24];
        const auto r = std::to_chars(buf, buf + sizeof buf, v);
        out.append(buf, r.ptr);
    }

private:
    const Spec& spec_;
    std::vector<std::vector<std::string>> labels_;
    std::vector<std::string> names_, actions_;
};

Json value_json(const Factor& f, std::uint64_t p) {
    if (!f.labels.empty()) return f.labels[p];
    if (f.kind == FactorKind::numeric) return f.lo + static_cast<std::int64_t>(p);
    return p;
}

Json state_json(const Space& space, StateIndex s) {
    Json a = Json::array();
    for (std::size_t j = 0; j < space.factors.size(); ++j)
        a.push_back(value_json(space.factors[j], position(space, s, j)));
    return a;
}

Json optional_json(const std::optional<std::uint64_t>& v) { return v ? Json(*v) : Json(nullptr); }

Json spec_json(const Spec& spec) {
    Json factors = Json::array();
    for (const Factor& f : spec.space.factors) {
        Json j;
        j["name"] = f.name;
        j["kind"] = to_string(f.kind);
        if (f.kind == FactorKind::numeric)
            j["range"] = {f.lo, f.lo + static_cast<std::int64_t>(f.size - 1)};
        else if (!f.labels.empty())
            j["values"] = f.labels;
        else
            j["size"] = f.size;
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
    if (!spec.validity.constraints.empty()) {
        Json list = Json::array();
        for (const Constraint& c : spec.validity.constraints) list.push_back(c.expression);
        j["constraints"] = list;
    }
    if (!spec.validity.forbid.empty()) {
        Json list = Json::array();
        for (const ForbiddenAssignment& f : spec.validity.forbid) {
            Json one = Json::object();
            for (const auto& [k, p] : f.positions)
                one[spec.space.factors[k].name] = value_json(spec.space.factors[k], p);
            list.push_back(one);
        }
        j["forbid"] = list;
    }
    return j;
}

std::string compact(const Json& j) {
    if (j.is_object()) {
        std::string s = "{";
        for (const auto& [key, value] : j.items())
            s += (s.size() > 1 ? ", " : "") + Json(key).dump() + ": " + compact(value);
        return s + "}";
    }
    if (j.is_array()) {
        std::string s = "[";
        for (const Json& v : j) s += (s.size() > 1 ? "," : "") + compact(v);
        return s + "]";
    }
    return j.dump();
}

// Pretty-printing for diffs: arrays of scalars and objects inside arrays stay on
// one line, so each state and each counterfactual is one line.
void emit(std::string& out, const Json& j, int indent) {
    const std::string pad(static_cast<std::size_t>(indent) * 2, ' ');
    const std::string inner(static_cast<std::size_t>(indent + 1) * 2, ' ');
    if (j.is_object()) {
        if (j.empty()) {
            out += "{}";
            return;
        }
        out += "{\n";
        bool first = true;
        for (const auto& [key, value] : j.items()) {
            if (!first) out += ",\n";
            first = false;
            out += inner + Json(key).dump() + ": ";
            emit(out, value, indent + 1);
        }
        out += "\n" + pad + "}";
    } else if (j.is_array()) {
        bool scalars = true;
        for (const Json& v : j) scalars = scalars && v.is_primitive();
        if (j.empty() || scalars) {
            out += j.dump();
            return;
        }
        out += "[\n";
        for (std::size_t i = 0; i < j.size(); ++i) out += inner + compact(j[i]) + (i + 1 < j.size() ? ",\n" : "\n");
        out += pad + "]";
    } else {
        out += j.dump();
    }
}

// A list of one-line items under `key` at object depth 2, or null.
template <class Each>
void emit_list(std::string& out, const char* key, bool listed, std::size_t count, Each&& each, bool last) {
    out += std::string("    \"") + key + "\": ";
    if (!listed)
        out += "null";
    else if (count == 0)
        out += "[]";
    else {
        out += "[\n";
        std::size_t i = 0;
        each([&](auto&& write_item) {
            out += "      ";
            write_item(out);
            out += ++i < count ? ",\n" : "\n";
        });
        out += "    ]";
    }
    out += last ? "\n" : ",\n";
}

struct Listing {
    bool region = true, boundary = true;
    std::vector<std::string> notes;
};

Listing listing(const ReportInput& in) {
    const Explanation& ex = in.explanation;
    Listing l;
    const std::uint64_t n = ex.region.size();
    switch (in.region_output) {
        case RegionOutput::list: break;
        case RegionOutput::automatic:
            l.region = n <= kListLimit;
            l.boundary = ex.boundary_size <= kListLimit;
            break;
        case RegionOutput::summary:
        case RegionOutput::mask: l.region = l.boundary = false; break;
    }
    l.boundary = l.boundary && ex.boundary_listed;
    if (!l.region && in.region_output == RegionOutput::automatic)
        l.notes.push_back("region of " + std::to_string(n) + " states not listed (more than " +
                          std::to_string(kListLimit) + "; --region-output list or mask gives them)");
    if (!l.boundary && in.region_output != RegionOutput::summary && in.region_output != RegionOutput::mask)
        l.notes.push_back(std::to_string(ex.boundary_size) + " boundary counterfactuals not listed (more than " +
                          std::to_string(kListLimit) + ")");
    if (in.region_output == RegionOutput::mask) l.notes.push_back("region mask in " + in.mask_path);
    return l;
}

}  // namespace

std::string json_report(const ReportInput& in) {
    const Spec& spec = in.spec;
    const Explanation& ex = in.explanation;
    const StateWriter w(spec);
    const Listing l = listing(in);
    auto field = [](std::string& out, const char* key, const Json& value) {
        out += std::string("  \"") + key + "\": ";
        emit(out, value, 1);
        out += ",\n";
    };
    std::string out = "{\n";
    field(out, "schema", "rrcf.report/1");
    field(out, "tool", {{"name", "rrcf"}, {"version", kVersion}});
    field(out, "spec", spec_json(spec));
    field(out, "policy", {{"path", in.policy.path}, {"format", in.policy.format}, {"sha256", in.policy.sha256}});
    field(out, "mode", to_string(ex.mode));
    field(out, "limits",
          {{"max_distance", optional_json(in.options.max_distance)},
           {"max_expanded", optional_json(in.options.max_expanded)},
           {"max_policy_queries", optional_json(in.options.max_policy_queries)},
           {"max_depth", optional_json(in.options.max_depth)}});
    field(out, "complete",
          {{"region", ex.complete.region},
           {"boundary", ex.complete.boundary},
           {"radius", ex.complete.radius},
           {"tied_minima", ex.complete.tied_minima}});
    field(out, "stopped", ex.stopped ? Json(to_string(*ex.stopped)) : Json(nullptr));
    field(out, "seed",
          {{"state", state_json(spec.space, ex.seed)},
           {"index", ex.seed},
           {"action", ex.seed_action},
           {"action_label", label(spec, ex.seed_action)}});

    out += "  \"region\": {\n    \"size\": " + std::to_string(ex.region.size()) + ",\n";
    emit_list(
        out, "states", l.region, ex.region.size(),
        [&](auto&& item) { ex.region.for_each([&](StateIndex s) { item([&](std::string& o) { w.state(o, s); }); }); },
        true);
    out += "  },\n";

    auto number_or_null = [](const std::optional<Distance>& d) { return d ? std::to_string(*d) : std::string("null"); };
    out += "  \"counterfactuals\": {\n    \"search\": \"" + std::string(to_string(ex.cf_search)) +
           "\",\n    \"status\": \"" + std::string(to_string(ex.status)) +
           "\",\n    \"rho\": " + number_or_null(ex.rho) +
           ",\n    \"metric_minimal\": " + (ex.metric_minimal ? "true" : "false") +
           ",\n    \"nearest_invalid\": " + number_or_null(ex.nearest_invalid) + ",\n";
    auto cf_list = [&](const std::vector<Counterfactual>& list) {
        return [&](auto&& item) {
            for (const Counterfactual& c : list) item([&](std::string& o) { w.counterfactual(o, ex.seed, c); });
        };
    };
    emit_list(out, "minimal", true, ex.minimal.size(), cf_list(ex.minimal), false);
    emit_list(out, "boundary", l.boundary, ex.boundary.size(), cf_list(ex.boundary), false);
    out += "    \"boundary_size\": " + std::to_string(ex.boundary_size) + "\n  },\n";
    out += "  \"targets\": [";
    for (std::size_t i = 0; i < ex.targets.size(); ++i) {
        const TargetResult& t = ex.targets[i];
        out += i ? ",\n    {\n" : "\n    {\n";
        out += "      \"action\": " + std::to_string(t.action) +
               ",\n      \"action_label\": " + Json(label(spec, t.action)).dump() + ",\n      \"status\": \"" +
               to_string(t.status) + "\",\n      \"distance\": " + number_or_null(t.distance) + ",\n      \"states\": ";
        if (t.states.empty())
            out += "[]";
        else {
            out += "[\n";
            for (std::size_t k = 0; k < t.states.size(); ++k) {
                out += "        ";
                w.counterfactual(out, ex.seed, t.states[k]);
                out += k + 1 < t.states.size() ? ",\n" : "\n";
            }
            out += "      ]";
        }
        out += "\n    }";
    }
    out += ex.targets.empty() ? "],\n" : "\n  ],\n";
    field(out, "notes", l.notes);
    out += "  \"stats\": ";
    emit(out,
         {{"visited", ex.stats.visited},
          {"opened", ex.stats.opened},
          {"policy_queries", ex.stats.policy_queries},
          {"elapsed_s", ex.stats.elapsed_s},
          {"load_s", ex.stats.load_s},
          {"materialize_s", ex.stats.materialize_s},
          {"walk", ex.walk ? Json{{"opened", ex.walk->opened},
                                  {"policy_queries", ex.walk->policy_queries},
                                  {"invalid", ex.walk->invalid},
                                  {"stopped", ex.walk->stopped ? Json(to_string(*ex.walk->stopped)) : Json(nullptr)},
                                  {"elapsed_s", ex.walk->elapsed_s}}
                           : Json(nullptr)}},
         1);
    out += "\n}\n";
    return out;
}

std::string csv_report(const ReportInput& in) {
    const Spec& spec = in.spec;
    const Space& space = spec.space;
    const Explanation& ex = in.explanation;
    const Listing l = listing(in);
    std::ostringstream out;
    out << "role,index,distance,action,action_label";
    for (const Factor& f : space.factors) out << "," << f.name;
    out << "\n";
    auto row = [&](const char* role, StateIndex s, Distance d, ActionId a) {
        out << role << "," << s << "," << d << "," << a << "," << label(spec, a);
        for (std::size_t j = 0; j < space.factors.size(); ++j)
            out << "," << value_text(space.factors[j], position(space, s, j));
        out << "\n";
    };
    row("seed", ex.seed, 0, ex.seed_action);
    if (l.region)
        ex.region.for_each([&](StateIndex s) { row("region", s, distance(space, ex.seed, s), ex.seed_action); });
    for (const Counterfactual& c : ex.minimal) row("minimal", c.state, c.distance, c.action);
    if (l.boundary)
        for (const Counterfactual& c : ex.boundary) row("boundary", c.state, c.distance, c.action);
    for (const TargetResult& t : ex.targets)
        for (const Counterfactual& c : t.states) row("target", c.state, c.distance, c.action);
    return out.str();
}

std::string change_text(const Space& space, StateIndex seed, StateIndex state) {
    std::string out;
    for (std::size_t j = 0; j < space.factors.size(); ++j) {
        const std::uint64_t from = position(space, seed, j), to = position(space, state, j);
        if (from == to) continue;
        if (!out.empty()) out += ", ";
        out +=
            space.factors[j].name + " " + value_text(space.factors[j], from) + "→" + value_text(space.factors[j], to);
    }
    return out;
}

std::string text_report(const ReportInput& in) {
    const Spec& spec = in.spec;
    const Explanation& ex = in.explanation;
    std::ostringstream out;
    out << label(spec, ex.seed_action) << " at " << state_text(spec.space, ex.seed) << "; region " << ex.region.size()
        << (ex.region.size() == 1 ? " state" : " states") << (ex.complete.region ? "" : " (partial)") << "; ";
    switch (ex.status) {
        case CounterfactualStatus::found:
            out << "ρ=" << *ex.rho << "; " << ex.minimal.size() << " minimal counterfactual"
                << (ex.minimal.size() == 1 ? "" : "s") << ":\n";
            break;
        case CounterfactualStatus::proven_absent: out << "no counterfactual: every state has this action\n"; break;
        case CounterfactualStatus::unknown:
            out << "ρ " << (ex.rho ? "=" + std::to_string(*ex.rho) : std::string("unknown"));
            if (ex.stopped) out << " (stopped by " << to_string(*ex.stopped) << ")";
            if (!ex.minimal.empty())
                out << "; nearest met so far at distance " << ex.minimal.front().distance << ", not certified:";
            out << "\n";
            break;
    }
    for (const Counterfactual& c : ex.minimal)
        out << "  " << change_text(spec.space, ex.seed, c.state) << " ⇒ " << label(spec, c.action) << "\n";
    if (ex.cf_search == CfSearch::ball)
        out << "counterfactuals by metric walk (--cf-search ball)\n";
    else if (ex.nearest_invalid && ex.status == CounterfactualStatus::found)
        out << (ex.metric_minimal ? "metric-minimal: no invalid state nearer than ρ\n"
                                  : "not proven metric-minimal: an invalid state at distance " +
                                        std::to_string(*ex.nearest_invalid) + " (try --cf-search ball)\n");
    for (const TargetResult& t : ex.targets) {
        out << "why not " << label(spec, t.action) << "? ";
        switch (t.status) {
            case TargetStatus::found: out << "nearest at distance " << *t.distance << ":\n"; break;
            case TargetStatus::proven_absent: out << "no valid state chooses it\n"; break;
            case TargetStatus::not_found: out << "not found within the bounds and budgets\n"; break;
            case TargetStatus::unknown:
                out << "met, but not certified (stopped by " << (ex.walk->stopped ? to_string(*ex.walk->stopped) : "?")
                    << "):\n";
                break;
        }
        for (const Counterfactual& c : t.states) out << "  " << change_text(spec.space, ex.seed, c.state) << "\n";
    }
    out << "mode " << to_string(ex.mode) << "; " << ex.boundary_size << " boundary counterfactuals; visited "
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

void write_region_mask(const std::string& path, const Space& space, const StateSet& region, bool overwrite) {
    std::string header = "{'descr': '|u1', 'fortran_order': False, 'shape': (" + std::to_string(space.size) + ",), }";
    while ((10 + header.size() + 1) % 64) header += ' ';
    header += '\n';
    write_output_streamed(path, overwrite, [&](const ByteSink& sink) {
        std::string head = "\x93NUMPY";
        head += '\x01';
        head += '\x00';
        head += static_cast<char>(header.size() & 0xff);
        head += static_cast<char>(header.size() >> 8);
        sink(head.data(), head.size());
        sink(header.data(), header.size());
        std::vector<char> buffer;
        buffer.reserve(1 << 20);
        auto put = [&](char c) {
            buffer.push_back(c);
            if (buffer.size() == buffer.capacity()) {
                sink(buffer.data(), buffer.size());
                buffer.clear();
            }
        };
        StateIndex next = 0;  // the first index not yet written
        region.for_each([&](StateIndex s) {
            for (; next < s; ++next) put(0);
            put(1);
            ++next;
        });
        for (; next < space.size; ++next) put(0);
        sink(buffer.data(), buffer.size());
    });
}

}  // namespace rrcf
