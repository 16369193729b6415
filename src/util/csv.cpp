#include "util/csv.hpp"

#include <cctype>
#include <string_view>

#include "rrcf/error.hpp"

namespace rrcf::csv {

std::vector<std::string> split(const std::string& line, const std::string& path, int lineno) {
    std::vector<std::string> cells;
    std::string cell;
    bool quoted = false;
    for (std::size_t i = 0; i < line.size(); ++i) {
        const char c = line[i];
        if (quoted) {
            if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
                cell += '"';
                ++i;
            } else if (c == '"')
                quoted = false;
            else
                cell += c;
        } else if (c == '"' && cell.find_first_not_of(" \t") == std::string::npos) {
            quoted = true;
            cell.clear();
        } else if (c == ',') {
            cells.push_back(cell);
            cell.clear();
        } else {
            cell += c;
        }
    }
    if (quoted) throw Error(path, lineno, "unterminated quoted cell", "close the \" of the cell");
    cells.push_back(cell);
    for (std::string& s : cells) {
        const auto b = s.find_first_not_of(" \t");
        const auto e = s.find_last_not_of(" \t");
        s = b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
    }
    return cells;
}

namespace {
bool plain_number(const std::string& s) {
    std::size_t i = s[0] == '-' || s[0] == '+' ? 1 : 0, digits = 0, dots = 0;
    for (; i < s.size(); ++i) {
        if (std::isdigit(static_cast<unsigned char>(s[i])))
            ++digits;
        else if (s[i] == '.' && ++dots == 1)
            continue;
        else
            return false;
    }
    return digits > 0;
}
}  // namespace

std::string cell(const std::string& text) {
    const bool formula =
        !text.empty() && std::string_view("=+-@\t\r").find(text[0]) != std::string_view::npos && !plain_number(text);
    const std::string safe = formula ? "'" + text : text;
    if (safe.find_first_of(",\"\n\r") == std::string::npos) return safe;
    std::string q = "\"";
    for (char c : safe) q += c == '"' ? std::string("\"\"") : std::string(1, c);
    return q + "\"";
}

std::string without_bom(std::string text) {
    if (text.starts_with("\xEF\xBB\xBF")) text.erase(0, 3);
    return text;
}

}  // namespace rrcf::csv
