// The CSV report: one row per state.
#include <sstream>

#include "report/listing.hpp"
#include "util/csv.hpp"
#include "rrcf/report.hpp"

namespace rrcf {

namespace {
std::string label(const Spec& spec, ActionId a) { return spec.actions.at(static_cast<std::size_t>(a)); }
}  // namespace

std::string csv_report(const ReportInput& in) {
    const Spec& spec = in.spec;
    const Space& space = spec.space;
    const Explanation& ex = in.explanation;
    const Listing l = listing(in);
    std::ostringstream out;
    out << "role,index,distance,action,action_label";
    for (const Factor& f : space.factors) out << "," << csv::cell(f.name);
    out << "\n";
    auto row = [&](const char* role, StateIndex s, Distance d, ActionId a) {
        out << role << "," << s << "," << d << "," << a << "," << csv::cell(label(spec, a));
        for (std::size_t j = 0; j < space.factors.size(); ++j)
            out << "," << csv::cell(value_text(space.factors[j], position(space, s, j)));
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

}  // namespace rrcf
