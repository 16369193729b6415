// The text report: a short summary for a person at a terminal.
#include <iomanip>
#include <sstream>

#include "report/listing.hpp"
#include "rrcf/report.hpp"
#include "util/utf8.hpp"

namespace rrcf {

namespace {
std::string label(const Spec& spec, ActionId a) { return spec.actions.at(static_cast<std::size_t>(a)); }

// The first `listed` of `states`, a screenful on a terminal, then how many more.
template <class Line>
void print_list(std::ostringstream& out, const std::vector<Counterfactual>& states, std::uint64_t listed,
                const ReportInput& in, Line&& line) {
    std::uint64_t shown = listed;
    if (in.terminal && in.region_output != RegionOutput::list) shown = std::min(shown, kScreenfulLimit);
    for (std::uint64_t i = 0; i < shown; ++i) out << "  " << line(states[i]) << "\n";
    if (shown < states.size())
        out << "  … " << states.size() - shown << " more (--region-output list prints them all)\n";
}
}  // namespace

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

namespace {

// "margin: SOUTH wins by 0.418 (its score minus the best other's)", or the exact tie.
void margin_line(std::ostringstream& out, const ReportInput& in) {
    if (!in.margin) return;
    const std::string chosen = label(in.spec, in.explanation.seed_action);
    if (in.margin->tied.empty()) {
        out << "margin: " << chosen << " wins by " << std::setprecision(6) << in.margin->margin
            << " (its score minus the best other's)\n";
        return;
    }
    std::string others;
    for (const ActionId a : in.margin->tied) others += (others.empty() ? "" : ", ") + label(in.spec, a);
    out << "margin: 0, an exact tie with " << others << " (" << chosen << " taken as the first of them)\n";
}

}  // namespace

std::string text_report(const ReportInput& in) {
    const Spec& spec = in.spec;
    const Explanation& ex = in.explanation;
    const Listing l = listing(in);
    std::ostringstream out;
    for (const PolicySetting& s : in.policy_settings)
        if (s.key == "agent") out << s.value << ": ";  // a Markov game: whose decision
    out << label(spec, ex.seed_action) << " at " << state_text(spec.space, ex.seed) << "; region " << ex.region_size()
        << (ex.region_size() == 1 ? " state" : " states") << (ex.boxes ? " in " + std::to_string(ex.boxes->boxes.size()) + " boxes" : "") << (ex.complete.region ? "" : " (partial)") << "; ";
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
    print_list(out, ex.minimal, l.minimal, in, [&](const Counterfactual& c) {
        return change_text(spec.space, ex.seed, c.state) + " ⇒ " + label(spec, c.action);
    });
    if (ex.cf_search == CfSearch::ball)
        out << "counterfactuals by metric walk (--cf-search ball)\n";
    else if (ex.nearest_invalid && ex.status == CounterfactualStatus::found)
        out << (ex.metric_minimal ? "metric-minimal: no invalid state nearer than ρ\n"
                                  : "not proven metric-minimal: an invalid state at distance " +
                                        std::to_string(*ex.nearest_invalid) + " (try --cf-search ball)\n");
    margin_line(out, in);
    for (std::size_t i = 0; i < ex.targets.size(); ++i) {
        const TargetResult& t = ex.targets[i];
        out << "why not " << label(spec, t.action) << "? ";
        if (t.action == ex.seed_action) {  // asked in a batch of seeds with several actions, say
            out << "it is the action taken here\n";
            continue;
        }
        switch (t.status) {
            case TargetStatus::found: out << "nearest at distance " << *t.distance << ":\n"; break;
            case TargetStatus::proven_absent: out << "no valid state chooses it\n"; break;
            case TargetStatus::not_found: out << "not found within the bounds and budgets\n"; break;
            case TargetStatus::unknown:
                out << "met, but not certified (stopped by " << (ex.walk->stopped ? to_string(*ex.walk->stopped) : "?")
                    << "):\n";
                break;
        }
        print_list(out, t.states, l.targets[i], in,
                   [&](const Counterfactual& c) { return change_text(spec.space, ex.seed, c.state); });
    }
    out << "mode " << to_string(ex.mode) << "; " << ex.boundary_size
        << (ex.boundary_size == 1 ? " boundary counterfactual" : " boundary counterfactuals") << "; visited "
        << ex.stats.visited << ", opened " << ex.stats.opened << ", policy queries " << ex.stats.policy_queries;
    // Why the run stopped, wherever the ρ line above did not say it.
    if (ex.stopped && ex.status != CounterfactualStatus::unknown) out << "; stopped by " << to_string(*ex.stopped);
    out << "\n";
    return utf8::printable(out.str(), "\n");  // labels and names come from the spec: no terminal escapes
}

}  // namespace rrcf
