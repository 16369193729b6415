// The CSV report: one row per state.
#include <sstream>

#include "report/listing.hpp"
#include "rrcf/report.hpp"
#include "util/csv.hpp"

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
    for (std::uint64_t i = 0; i < l.minimal; ++i)
        row("minimal", ex.minimal[i].state, ex.minimal[i].distance, ex.minimal[i].action);
    if (l.boundary)
        for (const Counterfactual& c : ex.boundary) row("boundary", c.state, c.distance, c.action);
    for (std::size_t t = 0; t < ex.targets.size(); ++t)
        for (std::uint64_t i = 0; i < l.targets[t]; ++i) {
            const Counterfactual& c = ex.targets[t].states[i];
            row("target", c.state, c.distance, c.action);
        }
    return out.str();
}

}  // namespace rrcf
