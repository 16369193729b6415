#pragma once
// What a report lists of the region and the boundary, and the notes saying
// what it leaves out (private to src/report/); the JSON and CSV writers share it.
#include <string>
#include <vector>

#include "rrcf/report.hpp"

namespace rrcf {

struct Listing {
    bool region = true, boundary = true;
    std::uint64_t minimal = 0;           // how many minimal counterfactuals are listed
    std::vector<std::uint64_t> targets;  // how many states of each target
    std::vector<std::string> notes;
};

Listing listing(const ReportInput& in);

}  // namespace rrcf
