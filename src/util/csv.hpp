#pragma once
// Splitting one CSV line into trimmed cells, with "quoted" cells (private to src/).
#include <string>
#include <vector>

namespace rrcf::csv {

std::vector<std::string> split(const std::string& line, const std::string& path, int lineno);
// A cell quoted when it holds a comma, a quote or a line break.
std::string quote(const std::string& cell);

}  // namespace rrcf::csv
