#include "table_policy.hpp"

#include <unordered_map>
#include <vector>

#include "csv_util.hpp"
#include "file_util.hpp"
#include "rrcf/error.hpp"
#include "rrcf/state.hpp"
#include "yaml_util.hpp"

namespace rrcf {

namespace {

const char* const kTableHint = "every state of the spec needs an entry";

// A state -> action table read into memory: dense over the index when the space
// is small enough, hashed otherwise.
class TablePolicy final : public Policy {
public:
    TablePolicy(const Spec& spec, std::string path)
        : space_(spec.space), path_(std::move(path)), dense_(spec.space.size <= (StateIndex{1} << 26)) {
        if (dense_) table_.assign(spec.space.size, kMissing);
    }

    // Returns the line of an earlier entry for the same state, or 0.
    int set(StateIndex s, ActionId a, int line) {
        if (dense_) {
            if (table_[s] != kMissing) return lines_[s];
            table_[s] = static_cast<std::int16_t>(a);
        } else {
            if (hashed_.count(s)) return lines_[s];
            hashed_[s] = a;
        }
        lines_[s] = line;
        return 0;
    }
    void done_loading() { lines_.clear(); }

    void act(std::span<const StateIndex> states, std::span<ActionId> actions) override {
        for (std::size_t i = 0; i < states.size(); ++i) {
            ActionId a = kMissing;
            if (dense_) {
                a = table_[states[i]];
            } else if (auto it = hashed_.find(states[i]); it != hashed_.end()) {
                a = it->second;
            }
            if (a == kMissing)
                throw Error(path_, "state " + state_text(space_, states[i]) + " (index " +
                                       std::to_string(states[i]) + ") is not in the table",
                            kTableHint);
            actions[i] = a;
        }
    }

private:
    static constexpr std::int16_t kMissing = -1;
    const Space& space_;
    std::string path_;
    bool dense_;
    std::vector<std::int16_t> table_;
    std::unordered_map<StateIndex, ActionId> hashed_;
    std::unordered_map<StateIndex, int> lines_;  // while loading, for duplicate messages
};

void check_action_count(const Spec& spec, const std::string& path) {
    if (spec.actions.size() > 32767)
        throw Error(path, "tables support at most 32767 actions", "declare fewer actions");
}

}  // namespace

std::unique_ptr<Policy> load_csv_policy(const Spec& spec, const std::string& path) {
    check_action_count(spec, path);
    const std::string text = files::read(path, "check the path given to --policy");
    const Space& space = spec.space;
    auto table = std::make_unique<TablePolicy>(spec, path);

    std::vector<std::string> lines;
    std::size_t start = 0;
    for (std::size_t i = 0; i <= text.size(); ++i)
        if (i == text.size() || text[i] == '\n') {
            std::string l = text.substr(start, i - start);
            if (!l.empty() && l.back() == '\r') l.pop_back();
            lines.push_back(std::move(l));
            start = i + 1;
        }
    std::size_t first = 0;
    while (first < lines.size() && lines[first].empty()) ++first;
    if (first == lines.size()) throw Error(path, "the CSV table is empty", "write a header of factor names and action");

    const std::size_t k = space.factors.size();
    std::string expected;
    for (const Factor& f : space.factors) expected += f.name + ",";
    expected += "action";
    const std::vector<std::string> header = csv::split(lines[first], path, static_cast<int>(first + 1));
    std::vector<std::size_t> column_of(k + 1, SIZE_MAX);  // factor j (k = action) -> column
    for (std::size_t c = 0; c < header.size(); ++c) {
        std::size_t j = 0;
        while (j < k && space.factors[j].name != header[c]) ++j;
        if (j == k && header[c] != "action")
            throw Error(path, static_cast<int>(first + 1), "unknown column '" + header[c] + "'",
                        "expected columns " + expected);
        if (column_of[j] != SIZE_MAX)
            throw Error(path, static_cast<int>(first + 1), "column '" + header[c] + "' appears twice");
        column_of[j] = c;
    }
    for (std::size_t j = 0; j <= k; ++j)
        if (column_of[j] == SIZE_MAX)
            throw Error(path, static_cast<int>(first + 1),
                        "missing column '" + (j < k ? space.factors[j].name : std::string("action")) + "'",
                        "expected columns " + expected);

    std::uint64_t rows = 0;
    Positions pos(k);
    for (std::size_t i = first + 1; i < lines.size(); ++i) {
        const int lineno = static_cast<int>(i + 1);
        if (lines[i].find_first_not_of(" \t") == std::string::npos) continue;
        const std::vector<std::string> cells = csv::split(lines[i], path, lineno);
        if (cells.size() != header.size())
            throw Error(path, lineno,
                        "row has " + std::to_string(cells.size()) + " cells, the header has " +
                            std::to_string(header.size()),
                        "one cell per column");
        for (std::size_t j = 0; j < k; ++j) pos[j] = parse_value(space.factors[j], cells[column_of[j]], path, lineno);
        const ActionId a = action_id(spec, cells[column_of[k]], path + ":" + std::to_string(lineno));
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

std::unique_ptr<Policy> load_index_map_policy(const Spec& spec, const std::string& path) {
    check_action_count(spec, path);
    const std::string text = files::read(path, "check the path given to --policy");
    const yaml::Reader r{path};
    const YAML::Node root = yaml::parse(text, path);
    if (!root.IsMap() || root.size() == 0)
        throw Error(path, yaml::line_of(root), "expected a mapping of state index to action index",
                    "e.g. {\"0\": 2, \"1\": 4}");
    auto table = std::make_unique<TablePolicy>(spec, path);
    for (const auto& kv : root) {
        const std::int64_t s = r.integer(kv.first, "a state index key");
        if (s < 0 || static_cast<std::uint64_t>(s) >= spec.space.size)
            r.fail(kv.first, "state index " + std::to_string(s) + " is outside the space",
                   "indices run 0.." + std::to_string(spec.space.size - 1));
        if (!kv.second.IsScalar()) r.fail(kv.second, "the action of state " + std::to_string(s) + " must be a scalar");
        const int line = yaml::line_of(kv.second);
        const ActionId a = action_id(spec, kv.second.Scalar(), path + ":" + std::to_string(line));
        if (int earlier = table->set(static_cast<StateIndex>(s), a, line))
            r.fail(kv.first, "state index " + std::to_string(s) + " appears twice",
                   "first at line " + std::to_string(earlier));
    }
    table->done_loading();
    return table;
}

}  // namespace rrcf
