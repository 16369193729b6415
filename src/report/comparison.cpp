// rrcf.compare/1 and its text, Markdown and CSV forms: one row per seed and
// policy, then the whole-space comparison when it was asked.
#include "rrcf/comparison.hpp"

#include <map>
#include <sstream>

#include "report/json_text.hpp"
#include "rrcf/report.hpp"
#include "rrcf/version.hpp"
#include "util/csv.hpp"
#include "util/utf8.hpp"

namespace rrcf {

GlobalComparison compare_atlases(const std::vector<const Atlas*>& atlases) {
    GlobalComparison g;
    const std::size_t n = atlases.empty() ? 0 : atlases.front()->action.size();
    for (StateIndex s = 0; s < n; ++s) {
        if (atlases.front()->action[s] < 0) continue;
        ++g.valid_states;
        bool same = true;
        for (const Atlas* a : atlases) same = same && a->action[s] == atlases.front()->action[s];
        if (same) {
            ++g.agree;
            continue;
        }
        if (++g.changed_count > kChangedListed) continue;
        g.changed.push_back(s);
        std::vector<std::int16_t> row;
        for (const Atlas* a : atlases) row.push_back(a->action[s]);
        g.actions.push_back(std::move(row));
    }
    for (const Atlas* a : atlases) {
        GlobalComparison::PerPolicy p;
        p.regions = a->regions.size();
        for (const AtlasRegion& r : a->regions) {
            p.largest_region = std::max(p.largest_region, r.size);
            p.singleton_regions += r.size == 1;
        }
        RhoHistogram rho = rho_histogram(*a);
        p.rho = std::move(rho.counts);
        p.no_rho = rho.none;
        g.policies.push_back(std::move(p));
    }
    return g;
}

namespace {

const std::string& label(const Spec& spec, ActionId a) { return spec.actions.at(static_cast<std::size_t>(a)); }

std::string rho_text(const ComparedResult& r) { return r.rho ? std::to_string(*r.rho) : "none"; }

// The status, with the caveat explain's text gives when rho is only the boundary's.
bool boundary_only(const ComparedResult& r) { return r.status == CounterfactualStatus::found && !r.metric_minimal; }
std::string status_text(const ComparedResult& r) {
    return std::string(to_string(r.status)) + (boundary_only(r) ? ", not metric-minimal" : "");
}
const char* const kBoundaryNote =
    "not metric-minimal: rho is the nearest counterfactual on the region's boundary; a nearer state, reached "
    "through invalid states, may take another action (--cf-search ball gives the metric minimum)";

bool any_boundary_only(const Comparison& c) {
    for (const ComparedSeed& s : c.seeds)
        for (const ComparedResult& r : s.results)
            if (boundary_only(r)) return true;
    return false;
}

// "P R→G ⇒ SOUTH; y 0→1 ⇒ WEST"
std::string minimal_text(const Spec& spec, StateIndex seed, const ComparedResult& r) {
    std::string out;
    for (const Counterfactual& c : r.minimal)
        out += (out.empty() ? "" : "; ") + change_text(spec.space, seed, c.state) + " ⇒ " + label(spec, c.action);
    return out.empty() ? "—" : out;
}

std::string rho_distribution(const GlobalComparison::PerPolicy& p) {
    std::string out;
    for (const auto& [rho, states] : p.rho)
        out += (out.empty() ? "" : ", ") + std::to_string(rho) + ": " + std::to_string(states);
    if (p.no_rho) out += (out.empty() ? "" : ", ") + std::string("none: ") + std::to_string(p.no_rho);
    return out;
}

std::string percent(std::uint64_t part, std::uint64_t whole) {
    std::ostringstream o;
    o.setf(std::ios::fixed);
    o.precision(1);
    o << (whole ? 100.0 * static_cast<double>(part) / static_cast<double>(whole) : 0.0) << "%";
    return o.str();
}

std::string changed_actions(const Comparison& c, std::size_t i) {
    std::string out;
    for (std::size_t p = 0; p < c.policies.size(); ++p)
        out += (p ? ", " : "") + c.policies[p].name + " " + label(c.spec, c.global->actions[i][p]);
    return out;
}

void global_text(std::ostringstream& out, const Comparison& c) {
    const GlobalComparison& g = *c.global;
    out << "all " << g.valid_states << " valid states: the policies agree on " << g.agree << " ("
        << percent(g.agree, g.valid_states) << "), differ on " << g.changed_count << "\n";
    for (std::size_t p = 0; p < c.policies.size(); ++p) {
        const auto& s = g.policies[p];
        out << "  " << c.policies[p].name << ": " << s.regions << " regions (largest " << s.largest_region << ", "
            << s.singleton_regions << " of one state); metric rho " << rho_distribution(s) << "\n";
    }
    constexpr std::size_t kShown = 20;  // a screenful; the JSON lists kChangedListed
    if (!g.changed.empty()) out << "changed states:\n";
    for (std::size_t i = 0; i < g.changed.size() && i < kShown; ++i)
        out << "  " << state_text(c.spec.space, g.changed[i]) << ": " << changed_actions(c, i) << "\n";
    if (g.changed_count > kShown)
        out << "  … " << g.changed_count - kShown << " more (--format json lists the first " << kChangedListed << ")\n";
}

}  // namespace

std::string comparison_text(const Comparison& c) {
    std::ostringstream out;
    std::size_t width = 6;
    for (const ComparedPolicy& p : c.policies) width = std::max(width, p.name.size());
    for (const ComparedSeed& s : c.seeds) {
        out << state_text(c.spec.space, s.state) << "\n";
        for (std::size_t p = 0; p < c.policies.size(); ++p) {
            const ComparedResult& r = s.results[p];
            std::string name = c.policies[p].name;
            name.resize(width, ' ');
            out << "  " << name << "  " << label(c.spec, r.action) << ", region " << r.region_size << ", rho "
                << rho_text(r) << " (" << status_text(r) << "): " << minimal_text(c.spec, s.state, r) << "\n";
        }
    }
    if (any_boundary_only(c)) out << kBoundaryNote << "\n";
    if (c.global) global_text(out, c);
    return out.str();
}

std::string comparison_markdown(const Comparison& c) {
    std::ostringstream out;
    const auto cell = [](std::string s) {  // a | inside a cell would end it
        for (std::size_t i = 0; (i = s.find('|', i)) != std::string::npos; i += 2) s.replace(i, 1, "\\|");
        return s;
    };
    for (const ComparedSeed& s : c.seeds) {
        out << "### " << cell(state_text(c.spec.space, s.state)) << "\n\n"
            << "| policy | action | region | ρ | status | minimal counterfactuals |\n|---|---|---|---|---|---|\n";
        for (std::size_t p = 0; p < c.policies.size(); ++p) {
            const ComparedResult& r = s.results[p];
            out << "| " << cell(c.policies[p].name) << " | " << cell(label(c.spec, r.action)) << " | " << r.region_size
                << " | " << rho_text(r) << " | " << status_text(r) << " | " << cell(minimal_text(c.spec, s.state, r))
                << " |\n";
        }
        out << "\n";
    }
    if (any_boundary_only(c)) out << "*" << kBoundaryNote << "*\n\n";
    if (c.global) {
        const GlobalComparison& g = *c.global;
        out << "### All " << g.valid_states << " valid states\n\nThe policies agree on " << g.agree << " ("
            << percent(g.agree, g.valid_states) << ") and differ on " << g.changed_count << ".\n\n"
            << "| policy | regions | largest | of one state | metric ρ: states |\n|---|---|---|---|---|\n";
        for (std::size_t p = 0; p < c.policies.size(); ++p) {
            const auto& s = g.policies[p];
            out << "| " << cell(c.policies[p].name) << " | " << s.regions << " | " << s.largest_region << " | "
                << s.singleton_regions << " | " << rho_distribution(s) << " |\n";
        }
        out << "\n";
    }
    return out.str();
}

std::string comparison_csv(const Comparison& c) {
    std::ostringstream out;
    out << "seed_index,seed,policy,action,action_label,region_size,rho,metric_minimal,status,minimal_count,minimal\n";
    for (const ComparedSeed& s : c.seeds)
        for (std::size_t p = 0; p < c.policies.size(); ++p) {
            const ComparedResult& r = s.results[p];
            out << s.state << "," << csv::cell(state_text(c.spec.space, s.state)) << ","
                << csv::cell(c.policies[p].name) << "," << r.action << "," << csv::cell(label(c.spec, r.action)) << ","
                << r.region_size << "," << (r.rho ? std::to_string(*r.rho) : "") << ","
                << (r.metric_minimal ? "true" : "false") << "," << to_string(r.status) << "," << r.minimal.size() << ","
                << csv::cell(r.minimal.empty() ? "" : minimal_text(c.spec, s.state, r)) << "\n";
        }
    return out.str();
}

std::string comparison_json(const Comparison& c) {
    const report_json::StateWriter w(c.spec);
    Json policies = Json::array();
    for (const ComparedPolicy& p : c.policies)
        policies.push_back(
            {{"name", p.name}, {"path", p.file.path}, {"format", p.file.format}, {"sha256", p.file.sha256}});
    Json seeds = Json::array();
    for (const ComparedSeed& s : c.seeds) {
        Json results = Json::array();
        for (std::size_t p = 0; p < c.policies.size(); ++p) {
            const ComparedResult& r = s.results[p];
            Json minimal = Json::array();
            for (const Counterfactual& m : r.minimal) {
                std::string text;
                w.counterfactual(text, s.state, m);
                minimal.push_back(Json::parse(text));
            }
            results.push_back({{"policy", c.policies[p].name},
                               {"action", r.action},
                               {"action_label", label(c.spec, r.action)},
                               {"region_size", r.region_size},
                               {"rho", r.rho ? Json(*r.rho) : Json(nullptr)},
                               {"metric_minimal", r.metric_minimal},
                               {"status", to_string(r.status)},
                               {"minimal", minimal}});
        }
        seeds.push_back(
            {{"state", report_json::state_json(c.spec.space, s.state)}, {"index", s.state}, {"results", results}});
    }
    Json j = {{"schema", "rrcf.compare/1"},
              {"tool", {{"name", "rrcf"}, {"version", kVersion}}},
              {"spec", report_json::spec_json(c.spec)},
              {"policies", policies},
              {"cf_search", to_string(c.cf_search)},
              {"seeds", seeds},
              {"all", nullptr}};
    if (c.global) {
        const GlobalComparison& g = *c.global;
        Json per = Json::array();
        for (std::size_t p = 0; p < c.policies.size(); ++p) {
            const auto& s = g.policies[p];
            Json rho = Json::array();
            for (const auto& [d, n] : s.rho) rho.push_back({{"rho", d}, {"states", n}});
            per.push_back({{"policy", c.policies[p].name},
                           {"regions", s.regions},
                           {"largest_region", s.largest_region},
                           {"singleton_regions", s.singleton_regions},
                           {"metric_rho", rho},
                           {"no_rho", s.no_rho}});
        }
        Json changed = Json::array();
        for (std::size_t i = 0; i < g.changed.size(); ++i) {
            Json actions = Json::array();
            for (std::size_t p = 0; p < c.policies.size(); ++p) actions.push_back(label(c.spec, g.actions[i][p]));
            changed.push_back({{"state", report_json::state_json(c.spec.space, g.changed[i])},
                               {"index", g.changed[i]},
                               {"actions", actions}});
        }
        j["all"] = {{"valid_states", g.valid_states},
                    {"agree", g.agree},
                    {"differ", g.changed_count},
                    {"changed", changed},
                    {"policies", per}};
    }
    std::string out;
    report_json::emit(out, j, 0);
    return out + "\n";
}

std::string write_comparison(ComparisonFormat format, const Comparison& c) {
    switch (format) {
        // The formats for people show labels with utf8::printable; CSV and JSON keep them exact.
        case ComparisonFormat::text: return utf8::printable(comparison_text(c), "\n");
        case ComparisonFormat::markdown: return utf8::printable(comparison_markdown(c), "\n");
        case ComparisonFormat::csv: return comparison_csv(c);
        case ComparisonFormat::json: return comparison_json(c);
    }
    return {};
}

}  // namespace rrcf
