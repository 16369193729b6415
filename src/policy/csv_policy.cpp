// CSV tables: a header of factor names and `action`, one row per state.
#include <algorithm>
#include <vector>

#include "policy/table.hpp"
#include "rrcf/error.hpp"
#include "rrcf/policy_file.hpp"
#include "rrcf/state.hpp"
#include "util/csv.hpp"
#include "util/files.hpp"

namespace rrcf {

namespace {

std::vector<std::string> split_lines(const std::string& text) {
    std::vector<std::string> lines;
    std::size_t start = 0;
    for (std::size_t i = 0; i <= text.size(); ++i)
        if (i == text.size() || text[i] == '\n') {
            std::string l = text.substr(start, i - start);
            if (!l.empty() && l.back() == '\r') l.pop_back();
            lines.push_back(std::move(l));
            start = i + 1;
        }
    return lines;
}

// The action columns: `action`, or `action.<agent>` for each agent of a Markov game.
std::vector<std::string> action_columns(const Spec& spec) {
    if (spec.agents.empty()) return {"action"};
    std::vector<std::string> names;
    for (const std::string& a : spec.agents) names.push_back("action." + a);
    return names;
}

// The column of each factor, then of each action column, from the header; every column named once.
std::vector<std::size_t> columns_of(const Spec& spec, const std::vector<std::string>& header, const std::string& path,
                                    int lineno) {
    std::vector<std::string> names;
    for (const Factor& f : spec.space.factors) names.push_back(f.name);
    for (const std::string& a : action_columns(spec)) names.push_back(a);
    std::string expected;
    for (const std::string& n : names) expected += (expected.empty() ? "" : ",") + n;
    std::vector<std::size_t> column_of(names.size(), SIZE_MAX);
    for (std::size_t c = 0; c < header.size(); ++c) {
        const std::size_t j =
            static_cast<std::size_t>(std::find(names.begin(), names.end(), header[c]) - names.begin());
        if (j == names.size())
            throw Error(path, lineno, "unknown column '" + header[c] + "'", "expected columns " + expected);
        if (column_of[j] != SIZE_MAX) throw Error(path, lineno, "column '" + header[c] + "' appears twice");
        column_of[j] = c;
    }
    for (std::size_t j = 0; j < names.size(); ++j)
        if (column_of[j] == SIZE_MAX)
            throw Error(path, lineno, "missing column '" + names[j] + "'", "expected columns " + expected);
    return column_of;
}

}  // namespace

std::unique_ptr<Policy> load_csv_policy(const Spec& spec, const std::string& path, const PolicyOptions& options) {
    check_action_count(spec, path);
    const std::vector<std::string> lines =
        split_lines(csv::without_bom(files::read(path, "check the path given to --policy")));
    const Space& space = spec.space;
    std::size_t first = 0;
    while (first < lines.size() && lines[first].empty()) ++first;
    if (first == lines.size()) throw Error(path, "the CSV table is empty", "write a header of factor names and action");
    const std::vector<std::string> header = csv::split(lines[first], path, static_cast<int>(first + 1));
    const std::vector<std::size_t> column_of = columns_of(spec, header, path, static_cast<int>(first + 1));
    const std::size_t action_column = column_of[space.factors.size() + agent_index(spec, options.agent).value_or(0)];

    auto table = std::make_unique<TablePolicy>(spec, path);
    const std::size_t k = space.factors.size();
    std::uint64_t rows = 0;
    Positions pos(k);
    for (std::size_t i = first + 1; i < lines.size(); ++i) {
        const int lineno = static_cast<int>(i + 1);
        if (lines[i].find_first_not_of(" \t") == std::string::npos) continue;
        const std::vector<std::string> cells = csv::split(lines[i], path, lineno);
        if (cells.size() != header.size())
            throw Error(
                path, lineno,
                "row has " + std::to_string(cells.size()) + " cells, the header has " + std::to_string(header.size()),
                "one cell per column");
        for (std::size_t j = 0; j < k; ++j) pos[j] = parse_value(space.factors[j], cells[column_of[j]], path, lineno);
        const ActionId a = action_id(spec, cells[action_column], path + ":" + std::to_string(lineno));
        const StateIndex s = state_index(space, pos);
        if (int earlier = table->set(s, a, lineno))
            throw Error(path, lineno, "state " + state_text(space, s) + " appears twice",
                        "first at line " + std::to_string(earlier) + "; keep one row per state");
        ++rows;
    }
    if (rows == 0) throw Error(path, "the CSV table has a header but no rows", kTableHint);
    table->done_loading();
    return table;
}

}  // namespace rrcf
