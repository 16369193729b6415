#include "rrcf/seeds.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <iostream>
#include <iterator>
#include <set>
#include <sstream>

#include "rrcf/error.hpp"
#include "rrcf/state.hpp"
#include "util/csv.hpp"
#include "util/files.hpp"

namespace rrcf {

namespace {

std::string trim(const std::string& s) {
    const auto b = s.find_first_not_of(" \t\r");
    const auto e = s.find_last_not_of(" \t\r");
    return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

// The state of one seed, or its error, from already split text.
void resolve_state(const Space& space, Seed& seed, const std::string& text, const std::string& source) {
    try {
        seed.state = parse_state(space, text, source, seed.line);
    } catch (const Error& e) {
        seed.error = e.message();
    }
}

std::string json_token(const nlohmann::json& v, const std::string& source, int line) {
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

std::vector<Seed> parse_seeds(const Space& space, const std::string& text, const std::string& source,
                              std::optional<SeedFormat> format) {
    std::vector<std::string> lines;
    {
        std::istringstream in(text);
        for (std::string l; std::getline(in, l);)
            lines.push_back(l.empty() || l.back() != '\r' ? l : l.substr(0, l.size() - 1));
    }
    auto content = [&](std::size_t i) {
        const std::string t = trim(lines[i]);
        return !t.empty() && t[0] != '#';
    };
    std::size_t first = 0;
    while (first < lines.size() && !content(first)) ++first;
    if (first == lines.size()) throw Error(source, "the seed list is empty", "one seed per line");

    const std::string head = trim(lines[first]);
    if (!format) {
        if (head[0] == '{')
            format = SeedFormat::jsonl;
        else if (head[0] == '[' && nlohmann::json::accept(head))
            format = SeedFormat::jsonl;
        else {
            // A header is a row of factor names (and maybe id).
            bool header = true;
            for (const std::string& cell : csv::split(head, source, static_cast<int>(first + 1))) {
                bool known = cell == "id";
                for (const Factor& f : space.factors) known = known || f.name == cell;
                header = header && known;
            }
            format = header ? SeedFormat::csv : SeedFormat::lines;
        }
    }

    std::vector<Seed> seeds;
    std::vector<std::size_t> column_of;  // CSV: factor j -> column; id column last
    std::size_t id_column = SIZE_MAX, columns = 0;
    for (std::size_t i = first; i < lines.size(); ++i) {
        if (!content(i)) continue;
        const int lineno = static_cast<int>(i + 1);
        const std::string line = trim(lines[i]);
        Seed seed;
        seed.line = lineno;
        seed.position = seeds.size();
        seed.id = std::to_string(lineno);
        switch (*format) {
            case SeedFormat::lines: resolve_state(space, seed, line, source); break;
            case SeedFormat::csv: {
                const std::vector<std::string> cells = csv::split(line, source, lineno);
                if (column_of.empty()) {  // the header
                    columns = cells.size();
                    column_of.assign(space.factors.size(), SIZE_MAX);
                    for (std::size_t c = 0; c < cells.size(); ++c) {
                        if (cells[c] == "id") {
                            id_column = c;
                            continue;
                        }
                        std::size_t j = 0;
                        while (j < space.factors.size() && space.factors[j].name != cells[c]) ++j;
                        if (j == space.factors.size())
                            throw Error(source, lineno, "unknown column '" + cells[c] + "'",
                                        "columns are factor names and id");
                        column_of[j] = c;
                    }
                    for (std::size_t j = 0; j < space.factors.size(); ++j)
                        if (column_of[j] == SIZE_MAX)
                            throw Error(source, lineno, "missing column '" + space.factors[j].name + "'",
                                        "the header names every factor");
                    continue;
                }
                if (cells.size() != columns)
                    throw Error(
                        source, lineno,
                        "row has " + std::to_string(cells.size()) + " cells, the header has " + std::to_string(columns),
                        "one cell per column");
                if (id_column != SIZE_MAX) seed.id = cells[id_column];
                std::string state;
                for (std::size_t j = 0; j < space.factors.size(); ++j)
                    state += (j ? "," : "") + space.factors[j].name + "=" + cells[column_of[j]];
                resolve_state(space, seed, state, source);
                break;
            }
            case SeedFormat::jsonl: {
                nlohmann::json v;
                try {
                    v = nlohmann::json::parse(line);
                } catch (const nlohmann::json::exception&) {  // parse errors, and numbers out of range
                    throw Error(source, lineno, "not a JSON value", "one JSON object or array per line");
                }
                std::string state;
                if (v.is_array()) {
                    for (const auto& x : v) state += (state.empty() ? "" : ",") + json_token(x, source, lineno);
                    if (v.empty()) state = "";
                } else if (v.is_object()) {
                    for (const auto& [key, value] : v.items()) {
                        if (key == "id") {
                            if (!value.is_string() && !value.is_number_integer())
                                throw Error(source, lineno, "id must be a string or an integer");
                            seed.id = value.is_string() ? value.get<std::string>() : value.dump();
                            continue;
                        }
                        state += (state.empty() ? "" : ",") + key + "=" + json_token(value, source, lineno);
                    }
                } else {
                    throw Error(source, lineno, "a seed must be a JSON object or array", "e.g. {\"x\": 0, \"y\": 1}");
                }
                if (state.empty())
                    seed.error = "empty state";
                else
                    resolve_state(space, seed, state, source);
                break;
            }
        }
        seeds.push_back(std::move(seed));
    }
    if (seeds.empty()) throw Error(source, "the seed list has no seeds", "one seed per line after the header");
    std::set<std::string> ids;
    for (const Seed& s : seeds) {
        if (!is_safe_seed_id(s.id))
            throw Error(source, s.line, "seed id '" + s.id + "' is not a safe file name",
                        "use letters, digits, '.', '_' and '-'");
        if (!ids.insert(s.id).second)
            throw Error(source, s.line, "seed id '" + s.id + "' is used twice", "ids must be unique");
    }
    return seeds;
}

std::vector<Seed> read_seeds(const Space& space, const std::string& path) {
    if (path == "-") {
        const std::string text((std::istreambuf_iterator<char>(std::cin)), std::istreambuf_iterator<char>());
        return parse_seeds(space, text, "<stdin>");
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
