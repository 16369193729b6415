#pragma once
// Seed lists for batch runs: CSV with a header of factor names, JSON Lines
// ({"x": 0, ...} or [0, 0, "R", "Y"]), or plain lines in --state syntax. An
// optional `id` column or key names a seed; otherwise its line number does.
#include <optional>
#include <string>
#include <vector>

#include "rrcf/space.hpp"

namespace rrcf {

struct Seed {
    std::string id;
    std::size_t position = 0;  // 0-based place in the list (shards select by it)
    int line = 0;
    std::optional<StateIndex> state;  // absent when the seed itself is bad
    std::string error;                // why, when absent
};

enum class SeedFormat { csv, jsonl, lines };

// Malformed files (bad JSON, a CSV row with the wrong cell count, duplicate or
// unsafe ids) throw rrcf::Error with file:line; a state that is not in the space
// becomes a Seed with an error, so the batch can go on.
std::vector<Seed> parse_seeds(const Space& space, const std::string& text, const std::string& source,
                              std::optional<SeedFormat> format = std::nullopt);
// Seed ids name files (reports/<id>.json): letters, digits, '.', '_' and '-',
// not starting with '.', at most 200 characters.
bool is_safe_seed_id(const std::string& id);

// Reads `path` ("-" for standard input); the format from the extension
// (.csv, .jsonl/.ndjson/.json) or else from the content.
std::vector<Seed> read_seeds(const Space& space, const std::string& path);

}  // namespace rrcf
