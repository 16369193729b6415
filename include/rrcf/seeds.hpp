#pragma once
// Seed lists for batch runs: CSV with a header of factor names, JSON Lines
// ({"x": 0, ...} or [0, 0, "R", "Y"]), or plain lines in --state syntax; or
// every valid state (--seeds all). An optional `id` column or key names a seed;
// otherwise its state does (readable_id), or for a bad seed its line.
#include <optional>
#include <string>
#include <vector>

#include "rrcf/space.hpp"
#include "rrcf/state_filter.hpp"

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

// Every state `valid` (nullptr: all) accepts, in index order; throws
// rrcf::Error("--seeds") above kMaxAllSeeds states.
inline constexpr StateIndex kMaxAllSeeds = 10'000'000;
std::vector<Seed> all_seeds(const Space& space, const StateFilter* valid);

// A state as a file-safe id: factor names and values joined by '-'
// ("x0-y1-PY-DG"); a byte other than a letter, digit, '_', '-' or '.' as _XX
// (its hex: "rain heavy" -> "rain_20heavy"); "state-<index>" past 200
// characters. Seed lists (and --seeds all) give a name that two states share
// "-2", "-3" ... in list order.
std::string readable_id(const Space& space, StateIndex state);

}  // namespace rrcf
