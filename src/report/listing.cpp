#include "report/listing.hpp"

namespace rrcf {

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

}  // namespace rrcf
