#include "rrcf/seeds.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <iostream>
#include <iterator>
#include <map>
#include <set>
#include <sstream>

#include "rrcf/error.hpp"
#include "rrcf/state.hpp"
#include "util/csv.hpp"
#include "util/files.hpp"
#include "util/json_input.hpp"

namespace rrcf {

namespace {

std::string trim(const std::string& s) {
    const auto b = s.find_first_not_of(" \t\r");
    const auto e = s.find_last_not_of(" \t\r");
    return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

// The state of one seed, or its error (a seed's error fails that seed only).
template <class Parse>
void resolve_state(Seed& seed, Parse&& parse) {
    try {
        seed.state = parse();
    } catch (const Error& e) {
        seed.error = e.message();
    }
}

std::string json_token(const nlohmann::ordered_json& v, const std::string& source, int line) {
    if (v.is_string()) return v.get<std::string>();
    if (v.is_number_integer()) return v.dump();
    throw Error(source, line, "seed values must be integers or labels, got " + v.dump(), "e.g. [0, 1, \"Y\", \"G\"]");
}

}  // namespace

bool is_safe_seed_id(const std::string& id) {
    if (id.empty() || id.size() > 200 || id[0] == '.') return false;
    for (char c : id)
        if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.')) return false;
    return true;
}

namespace {

// The lines of a seed list, CRs dropped; comments and blank lines are not content.
// A line longer than kMaxLine (no seed of 64 factors needs a tenth of it) is refused.
struct Lines {
    static constexpr std::size_t kMaxLine = std::size_t{1} << 20;
    std::vector<std::string> text;
    Lines(const std::string& all, const std::string& source) {
        std::istringstream in(all);
        for (std::string l; std::getline(in, l);) {
            if (l.size() > kMaxLine)
                throw Error(source, static_cast<int>(text.size() + 1),
                            "line is longer than " + std::to_string(kMaxLine >> 20) + " MiB", "one seed per line");
            text.push_back(l.empty() || l.back() != '\r' ? l : l.substr(0, l.size() - 1));
        }
    }
    bool content(std::size_t i) const {
        const std::string t = trim(text[i]);
        return !t.empty() && t[0] != '#';
    }
};

// JSON Lines when the first line is JSON; CSV when it is a row of factor names (and maybe id); else --state lines.
SeedFormat detect_format(const Space& space, const std::string& head, const std::string& source, int line) {
    if (head[0] == '{' || (head[0] == '[' && nlohmann::json::accept(head))) return SeedFormat::jsonl;
    for (const std::string& cell : csv::split(head, source, line)) {
        bool known = cell == "id";
        for (const Factor& f : space.factors) known = known || f.name == cell;
        if (!known) return SeedFormat::lines;
    }
    return SeedFormat::csv;
}

// A CSV seed list's columns, from its header: factor j's column, and the id column.
struct CsvColumns {
    std::vector<std::size_t> of_factor;
    std::size_t id = SIZE_MAX, count = 0;
};

CsvColumns read_header(const Space& space, const std::vector<std::string>& cells, const std::string& source,
                       int lineno) {
    CsvColumns c;
    c.count = cells.size();
    c.of_factor.assign(space.factors.size(), SIZE_MAX);
    for (std::size_t col = 0; col < cells.size(); ++col) {
        if (cells[col] == "id") {
            c.id = col;
            continue;
        }
        std::size_t j = 0;
        while (j < space.factors.size() && space.factors[j].name != cells[col]) ++j;
        if (j == space.factors.size())
            throw Error(source, lineno, "unknown column '" + cells[col] + "'", "columns are factor names and id");
        c.of_factor[j] = col;
    }
    for (std::size_t j = 0; j < space.factors.size(); ++j)
        if (c.of_factor[j] == SIZE_MAX)
            throw Error(source, lineno, "missing column '" + space.factors[j].name + "'",
                        "the header names every factor");
    return c;
}

void read_csv_row(const Space& space, const CsvColumns& columns, const std::vector<std::string>& cells, Seed& seed,
                  const std::string& source) {
    if (cells.size() != columns.count)
        throw Error(
            source, seed.line,
            "row has " + std::to_string(cells.size()) + " cells, the header has " + std::to_string(columns.count),
            "one cell per column");
    if (columns.id != SIZE_MAX) seed.id = cells[columns.id];
    std::vector<std::string_view> values;
    for (std::size_t j = 0; j < space.factors.size(); ++j) values.push_back(cells[columns.of_factor[j]]);
    resolve_state(seed, [&] { return state_from_values(space, values, source, seed.line); });
}

// {"x": 0, ..., "id": "a"} or [0, 0, "R", "Y"].
void read_json_row(const Space& space, const std::string& line, Seed& seed, const std::string& source) {
    const int lineno = seed.line;
    nlohmann::ordered_json v;
    try {
        v = json_input::parse(line);
    } catch (const json_input::Refused& e) {
        if (e.kind == json_input::Refused::Kind::syntax)
            throw Error(source, lineno, "not a JSON value", "one JSON object or array per line");
        throw Error(source, lineno, e.what(), "one flat JSON object or array per line, each key once");
    }
    std::vector<std::string> tokens, names;
    if (v.is_array()) {
        for (const auto& x : v) tokens.push_back(json_token(x, source, lineno));
    } else if (v.is_object()) {
        for (const auto& [key, value] : v.items()) {
            if (key == "id") {
                if (!value.is_string() && !value.is_number_integer())
                    throw Error(source, lineno, "id must be a string or an integer");
                seed.id = value.is_string() ? value.get<std::string>() : value.dump();
                continue;
            }
            names.push_back(key);
            tokens.push_back(json_token(value, source, lineno));
        }
    } else {
        throw Error(source, lineno, "a seed must be a JSON object or array", "e.g. {\"x\": 0, \"y\": 1}");
    }
    if (tokens.empty()) {
        seed.error = "empty state";
        return;
    }
    resolve_state(seed, [&] {
        if (v.is_array())
            return state_from_values(space, std::vector<std::string_view>(tokens.begin(), tokens.end()), source,
                                     lineno);
        std::vector<std::pair<std::string_view, std::string_view>> named;
        for (std::size_t i = 0; i < tokens.size(); ++i) named.emplace_back(names[i], tokens[i]);
        return state_from_named(space, named, source, lineno);
    });
}

// Seeds without an id of their own are named by their state; a state listed
// twice gets "-2", "-3" after its name; a bad seed keeps "line<N>".
void name_seeds(const Space& space, std::vector<Seed>& seeds, const std::vector<bool>& named) {
    std::set<std::string> given;
    for (std::size_t i = 0; i < seeds.size(); ++i)
        if (named[i]) given.insert(seeds[i].id);
    std::map<std::string, int> uses;
    for (std::size_t i = 0; i < seeds.size(); ++i) {
        if (named[i]) continue;
        Seed& s = seeds[i];
        const std::string base = s.state ? readable_id(space, *s.state) : "line" + std::to_string(s.line);
        int& n = uses[base];
        std::string id;
        do id = ++n == 1 ? base : base + "-" + std::to_string(n);
        while (given.count(id));
        given.insert(id);
        s.id = id;
    }
}

void check_ids(const std::vector<Seed>& seeds, const std::string& source) {
    std::set<std::string> ids;
    for (const Seed& s : seeds) {
        if (!is_safe_seed_id(s.id))
            throw Error(source, s.line, "seed id '" + s.id + "' is not a safe file name",
                        "use letters, digits, '.', '_' and '-'");
        if (!ids.insert(s.id).second)
            throw Error(source, s.line, "seed id '" + s.id + "' is used twice", "ids must be unique");
    }
}

}  // namespace

std::vector<Seed> parse_seeds(const Space& space, const std::string& text, const std::string& source,
                              std::optional<SeedFormat> format) {
    const Lines lines(csv::without_bom(text), source);
    std::size_t first = 0;
    while (first < lines.text.size() && !lines.content(first)) ++first;
    if (first == lines.text.size()) throw Error(source, "the seed list is empty", "one seed per line");
    if (!format) format = detect_format(space, trim(lines.text[first]), source, static_cast<int>(first + 1));

    std::vector<Seed> seeds;
    std::optional<CsvColumns> columns;
    for (std::size_t i = first; i < lines.text.size(); ++i) {
        if (!lines.content(i)) continue;
        const std::string line = trim(lines.text[i]);
        Seed seed;
        seed.line = static_cast<int>(i + 1);
        seed.position = seeds.size();
        switch (*format) {
            case SeedFormat::lines:
                resolve_state(seed, [&] { return parse_state(space, line, source, seed.line); });
                break;
            case SeedFormat::jsonl: read_json_row(space, line, seed, source); break;
            case SeedFormat::csv: {
                const std::vector<std::string> cells = csv::split(line, source, seed.line);
                if (!columns) {
                    columns = read_header(space, cells, source, seed.line);
                    continue;
                }
                read_csv_row(space, *columns, cells, seed, source);
                break;
            }
        }
        seeds.push_back(std::move(seed));
    }
    if (seeds.empty()) throw Error(source, "the seed list has no seeds", "one seed per line after the header");
    std::vector<bool> named;
    for (const Seed& s : seeds) named.push_back(!s.id.empty());
    name_seeds(space, seeds, named);
    check_ids(seeds, source);
    return seeds;
}

std::string readable_id(const Space& space, StateIndex state) {
    std::string id;
    for (std::size_t j = 0; j < space.factors.size(); ++j) {
        const Factor& f = space.factors[j];
        id += (j ? "-" : "") + f.name + value_text(f, position(space, state, j));
    }
    // Unsafe bytes as _XX (hex), so that labels differing only in them stay apart.
    static const char* const kHex = "0123456789abcdef";
    std::string safe;
    for (char c : id) {
        const auto u = static_cast<unsigned char>(c);
        if (std::isalnum(u) || c == '-' || c == '.' || c == '_')
            safe += c;
        else
            safe += std::string("_") + kHex[u >> 4] + kHex[u & 15];
    }
    if (safe.size() > 200 || safe[0] == '.') return "state-" + std::to_string(state);
    return safe;
}

std::vector<Seed> all_seeds(const Space& space, const StateFilter* valid) {
    if (space.size > kMaxAllSeeds)
        throw Error("--seeds",
                    "all: the space has " + std::to_string(space.size) + " states, more than " +
                        std::to_string(kMaxAllSeeds) + " seeds a batch holds",
                    "give a seed list, or split the space by constraints");
    std::vector<Seed> seeds;
    for (StateIndex s = 0; s < space.size; ++s) {
        if (valid && !valid->valid(s)) continue;
        Seed seed;
        seed.position = seeds.size();
        seed.line = static_cast<int>(std::min<StateIndex>(seeds.size() + 1, INT32_MAX));
        seed.state = s;
        seeds.push_back(std::move(seed));
    }
    if (seeds.empty()) throw Error("--seeds", "all: the spec's constraints leave no valid state");
    std::vector<bool> named(seeds.size(), false);
    name_seeds(space, seeds, named);  // two states whose names coincide ("a_20" and "a ") get "-2"
    check_ids(seeds, "--seeds all");
    return seeds;
}

std::vector<Seed> read_seeds(const Space& space, const std::string& path) {
    if (path == "-") {
        return parse_seeds(space, files::read_stdin("give the seeds as a file, a pipe or --seeds all"), "<stdin>");
    }
    std::string ext = std::filesystem::path(path).extension().string();
    std::optional<SeedFormat> format;
    if (ext == ".csv")
        format = SeedFormat::csv;
    else if (ext == ".jsonl" || ext == ".ndjson" || ext == ".json")
        format = SeedFormat::jsonl;
    return parse_seeds(space, files::read(path, "check the path given to --seeds"), path, format);
}

}  // namespace rrcf
