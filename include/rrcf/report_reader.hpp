#pragma once
// Reading an rrcf.report/1 file back (the writer is report.hpp; the schema,
// field by field, is docs/reports.md). The reader is typed and validating:
// every state, index, action, label, factor value and distance is checked
// against the spec it is read with, so render, diff, merge, resume and verify
// never act on a damaged or foreign report. How fields agree with each other
// (an action and its label, a size and its list, a distance and its state, the
// changes and the states) is a claim, left to rrcf verify; diff compares what
// a person reads (labels), render draws the action indices.
#include <optional>
#include <string>
#include <vector>

#include "rrcf/decision_margin.hpp"
#include "rrcf/policy_file.hpp"
#include "rrcf/search.hpp"
#include "rrcf/spec.hpp"

namespace rrcf {

// One factor that differs between the seed and a counterfactual, by positions.
struct FactorChange {
    std::size_t factor = 0;
    std::uint64_t from = 0, to = 0;
    bool operator==(const FactorChange&) const = default;
};

struct StoredCounterfactual : Counterfactual {
    ActionId labelled = 0;              // the action its action_label names
    std::vector<FactorChange> changes;  // as the report lists them
};

struct StoredTarget {
    ActionId action = 0;
    ActionId labelled = 0;
    TargetStatus status = TargetStatus::not_found;
    std::optional<Distance> distance;
    std::vector<StoredCounterfactual> states;  // the first `count`, or all
    std::uint64_t count = 0;                   // how many there are (older reports: the states listed)
};

struct StoredReport {
    std::string tool_version;
    PolicyFile policy;                           // as recorded: path, format, sha256
    std::vector<PolicySetting> policy_settings;  // policy.settings: a network's observation, a program's command
    Mode mode = Mode::exact;
    std::optional<Distance> max_distance;
    std::optional<std::uint64_t> max_expanded, max_policy_queries, max_depth;
    Completeness complete;
    std::optional<StopReason> stopped;
    StateIndex seed = 0;
    ActionId seed_action = 0;
    ActionId seed_labelled = 0;
    std::uint64_t region_size = 0;
    std::optional<std::vector<StateIndex>> region;  // as listed (ascending when written by rrcf); nullopt: not listed
    std::optional<std::vector<Box>> region_boxes;   // region.boxes (the bounds engine's large regions): disjoint, by lowest state
    // Keys added to rrcf.report/1 after its first writer: nullopt when absent.
    std::optional<CfSearch> cf_search;
    std::optional<bool> metric_minimal;
    std::optional<DecisionMargin> margin;  // seed.margin and seed.tied_with, when the policy had scores
    CounterfactualStatus status = CounterfactualStatus::unknown;
    std::optional<Distance> rho;
    std::optional<Distance> nearest_invalid;
    std::vector<StoredCounterfactual> minimal;                  // the first minimal_count, or all
    std::uint64_t minimal_count = 0;                            // how many there are (older reports: the states listed)
    std::optional<std::vector<StoredCounterfactual>> boundary;  // nullopt when not listed
    std::uint64_t boundary_size = 0;
    std::vector<StoredTarget> targets;
    std::vector<std::string> notes;
    SearchStats stats;
    std::optional<WalkStats> walk;
};

// Throws rrcf::Error(source, "<field>: <what>") when the text is not a report
// of this spec.
StoredReport read_report(const std::string& text, const Spec& spec, const std::string& source);

// The spec a report was made with, rebuilt from its `spec` section (it has no
// render block); throws rrcf::Error naming `source` when the section is damaged.
Spec spec_from_report(const std::string& text, const std::string& source);

}  // namespace rrcf
