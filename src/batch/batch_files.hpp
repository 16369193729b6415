#pragma once
// The files of a batch directory (private to src/), each with its writer and
// its typed, validating reader (the schemas are in docs/reports.md):
//   batch.json       rrcf.batch/1       what the batch is, and whether it is done
//   summary.jsonl    one SummaryRow per seed, in seed order (summary.csv: the same rows)
//   errors/<id>.json rrcf.seed-error/1  why a seed has no report
//   reports/<id>.json rrcf.report/1     (report_reader.hpp)
// A reader throws rrcf::Error naming the file and the field; nothing damaged is believed.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "rrcf/batch.hpp"
#include "rrcf/policy_options.hpp"
#include "rrcf/report_reader.hpp"
#include "rrcf/seeds.hpp"
#include "rrcf/spec.hpp"

namespace rrcf::batch_files {

struct Manifest {
    std::string tool_version;
    std::string spec;  // the --spec path given
    std::string policy_path, policy_sha256;
    std::optional<std::string> agent;  // Markov games: whose decisions (policy.agent; absent otherwise)
    std::optional<Backend> backend;    // networks: the runtime (policy.backend; absent for others and before it was kept)
    Mode mode = Mode::exact;
    // Keys added after the first writer: nullopt when a batch.json lacks them.
    std::optional<CfSearch> cf_search;
    std::optional<std::vector<ActionId>> targets;
    std::string seeds_source;
    std::vector<std::string> ids;  // every seed of the list, in order (all shards)
    Shard shard;
    bool done = false;
    struct Summary {
        std::size_t seeds = 0, ok = 0, failed = 0;
        std::optional<std::uint64_t> policy_evaluations;
    };
    std::optional<Summary> summary;
};

std::string manifest_text(const Manifest& m);
Manifest read_manifest(const std::string& path);
// The first part in which two batches differ, said as a phrase ("its targets
// differ"; spec, policy, agent, backend, mode, cf_search, targets, seeds, shard), or nullopt. `any_shard`: shards of one batch
// match (merge); else the shard must be the same too (resume). The seed list's path may differ.
std::optional<std::string> batch_difference(const Manifest& a, const Manifest& b, bool any_shard);

struct SummaryRow {
    std::string id;
    std::size_t position = 0;
    std::string state;                  // "0,0,R,Y", "" when the seed had none
    std::optional<std::string> action;  // the seed action's label; the rest are null for errors
    std::optional<std::uint64_t> region_size, minimal, visited, policy_queries;
    std::optional<Distance> rho;
    std::optional<bool> metric_minimal;  // null for errors, and in rows written before it
    std::optional<bool> complete;
    std::optional<double> elapsed_s;
    std::string status;  // "ok", "stopped: <reason>" or "error: <message>"
    bool ok() const { return status == "ok"; }
    bool has_report() const { return action.has_value(); }
};

// The same row from a report read back (resume) or from the explanation itself
// (a seed just explained: its report needs no second reading).
SummaryRow row_from_report(const StoredReport& report, const Spec& spec, const Seed& seed);
SummaryRow row_from_explanation(const Explanation& ex, const Spec& spec, const Seed& seed);
std::string summary_json_line(const SummaryRow& row);  // without the newline
// One line of summary.jsonl; throws rrcf::Error(source, line) when it is not a row.
SummaryRow read_summary_line(const std::string& text, const std::string& source, int line);
std::string summary_csv_header();                     // with its newline
std::string summary_csv_line(const SummaryRow& row);  // without

struct SeedError {
    std::string id;
    std::size_t position = 0;
    int line = 0;
    std::optional<std::string> state;
    std::string status;  // "error: <message>"
};
SeedError seed_error(const Spec& spec, const Seed& seed, const std::string& message);
std::string seed_error_text(const SeedError& e);
SeedError read_seed_error(const std::string& text, const std::string& source);
SummaryRow row_from_error(const SeedError& e);

// The row of a seed already done in `dir` (a report or an error record that
// matches the seed), else nullopt; a damaged file counts as not done (logged).
std::optional<SummaryRow> existing_row(const std::filesystem::path& dir, const Spec& spec, const Seed& seed);

}  // namespace rrcf::batch_files
