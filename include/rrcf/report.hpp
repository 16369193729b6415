#pragma once
// Reports: an explanation written as JSON (stable, diffable), CSV or text.
#include <optional>
#include <string>

#include "rrcf/decision_margin.hpp"
#include "rrcf/output.hpp"

#include "rrcf/policy_file.hpp"
#include "rrcf/region_output.hpp"
#include "rrcf/search.hpp"
#include "rrcf/spec.hpp"

namespace rrcf {

enum class ReportFormat { json, csv, text };
inline constexpr Named<ReportFormat> kReportFormatNames[] = {
    {ReportFormat::json, "json"}, {ReportFormat::csv, "csv"}, {ReportFormat::text, "text"}};
constexpr NameTable<ReportFormat> names_of(ReportFormat) { return {"format", kReportFormatNames}; }

struct ReportInput {
    const Spec& spec;
    const PolicyFile& policy;
    const SearchOptions& options;
    const Explanation& explanation;
    RegionOutput region_output = RegionOutput::automatic;
    std::string mask_path;                       // for RegionOutput::mask, as the report names it
    std::vector<PolicySetting> policy_settings;  // Policy::settings(): written under policy.settings when any
    bool terminal = false;                       // text for a terminal: each list a screenful at most
    std::optional<DecisionMargin> margin = {};   // the seed's, when the policy supplies scores
};

// JSON: schema rrcf.report/1, keys in a fixed order, states sorted, so two runs
// give byte-identical files apart from stats.elapsed_s.
std::string json_report(const ReportInput& in);
// CSV: one row per state: role,index,distance,action,action_label,<factors...>.
std::string csv_report(const ReportInput& in);
// Text: a short summary for a person at a terminal.
std::string text_report(const ReportInput& in);

std::string write_report(ReportFormat format, const ReportInput& in);

// "x 0→1, P R→G" for the factors in which `state` differs from `seed`.
std::string change_text(const Space& space, StateIndex seed, StateIndex state);

// A NumPy uint8 array over the state index, 1 for region states, written to its
// temporary file; commit() puts it in place.
PendingOutput region_mask_output(const std::string& path, const Space& space, const StateSet& region, bool overwrite);
// Where --region-output mask writes the minimal counterfactuals beside the region
// mask ("r.region.npy" -> "r.minimal.npy"), and that file: a NumPy uint64 array
// of their state indices, ascending.
std::string minimal_path(const std::string& mask_path);
PendingOutput state_indices_output(const std::string& path, const std::vector<Counterfactual>& states, bool overwrite);

}  // namespace rrcf
