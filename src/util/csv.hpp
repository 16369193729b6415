#pragma once
// Reading and writing CSV cells (private to src/).
#include <string>
#include <vector>

namespace rrcf::csv {

std::vector<std::string> split(const std::string& line, const std::string& path, int lineno);
// One cell as written to a CSV file (RFC 4180): quoted when it holds a comma, a
// quote or a line break, quotes doubled. A cell a spreadsheet would run as a
// formula (it begins with =, +, -, @, a tab or a CR and is not a plain number)
// is neutralised with a leading ' (OWASP's advice for CSV injection).
std::string cell(const std::string& text);

// The text without a UTF-8 byte order mark at its start (editors on Windows
// write one; it is not part of the first column's name).
std::string without_bom(std::string text);

}  // namespace rrcf::csv
