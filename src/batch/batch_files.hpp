#pragma once
// The files of a batch directory: summary rows, error records, and reading
// back what a (resumed, merged, diffed) batch left on disk (private to src/).
#include <nlohmann/json.hpp>

#include <filesystem>
#include <optional>
#include <string>

#include "rrcf/seeds.hpp"
#include "rrcf/spec.hpp"

namespace rrcf::batch_files {

using Json = nlohmann::ordered_json;

std::optional<Json> read_json(const std::string& path);  // nullopt when missing or unparsable

// Summary rows: id, position, state, action, region_size, rho, minimal,
// complete, visited, policy_queries, elapsed_s, status.
Json row_from_report(const Json& report, const Seed& seed);
Json error_record(const Spec& spec, const Seed& seed, const std::string& message);
Json row_from_error(const Json& record);
bool row_ok(const Json& row);
std::string summary_csv_header();               // with its newline
std::string summary_csv_line(const Json& row);  // without

// The row of a seed already done in `dir` (a report or an error record that
// matches the seed), else nullopt.
std::optional<Json> existing_row(const std::filesystem::path& dir, const Seed& seed);

}  // namespace rrcf::batch_files
