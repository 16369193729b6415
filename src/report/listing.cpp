#include "report/listing.hpp"

namespace rrcf {

namespace {
std::string cut_note(const std::string& what, std::uint64_t listed, std::uint64_t total) {
    return what + ": the first " + std::to_string(listed) + " of " + std::to_string(total) +
           " listed (--region-output list lists them all)";
}
}  // namespace

Listing listing(const ReportInput& in) {
    const Explanation& ex = in.explanation;
    Listing l;
    const std::uint64_t n = ex.region_size();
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
    if (ex.boxes) {  // never listed as states: written as boxes
        l.region = false;
        l.notes.push_back("region of " + std::to_string(n) + " states given as its " +
                          std::to_string(ex.boxes->boxes.size()) + " boxes (region.boxes in the JSON report)");
    }
    if (!l.region && !ex.boxes && in.region_output == RegionOutput::automatic)
        l.notes.push_back("region of " + std::to_string(n) + " states not listed (more than " +
                          std::to_string(kListLimit) + "; --region-output list or mask gives them)");
    if (!l.boundary && in.region_output != RegionOutput::summary && in.region_output != RegionOutput::mask)
        l.notes.push_back(std::to_string(ex.boundary_size) + " boundary counterfactuals not listed (more than " +
                          std::to_string(kListLimit) + ")");
    l.minimal = counterfactual_limit(in.region_output, ex.minimal.size());
    if (l.minimal < ex.minimal.size())
        l.notes.push_back(cut_note("minimal counterfactuals", l.minimal, ex.minimal.size()));
    for (const TargetResult& t : ex.targets) {
        l.targets.push_back(counterfactual_limit(in.region_output, t.states.size()));
        if (l.targets.back() < t.states.size())
            l.notes.push_back(cut_note("target " + in.spec.actions[static_cast<std::size_t>(t.action)] + " states",
                                       l.targets.back(), t.states.size()));
    }
    if (in.region_output == RegionOutput::summary || in.region_output == RegionOutput::mask) {
        if (!ex.boxes)
            l.notes.push_back("region of " + std::to_string(n) + " states not listed (--region-output " +
                              to_string(in.region_output) + "; list gives them)");
        if (ex.boundary_size)
            l.notes.push_back(std::to_string(ex.boundary_size) +
                              " boundary counterfactuals not listed (--region-output " + to_string(in.region_output) +
                              ")");
    }
    for (const PolicySetting& s : in.policy_settings)
        if (s.key == "min_margin")
            l.notes.push_back("--min-margin " + s.value + ": a state takes an action only when it wins by at least " +
                              s.value + " (no exact tie); where none does, it takes no-clear-winner");
    if (in.region_output == RegionOutput::mask) {
        l.notes.push_back("region mask in " + in.mask_path);
        l.notes.push_back("minimal counterfactuals' state indices in " + minimal_path(in.mask_path));
    }
    return l;
}

}  // namespace rrcf
