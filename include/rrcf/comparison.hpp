#pragma once
// Policies side by side (rrcf compare, docs/atlas.md): per seed and policy the
// action, region size, rho, status and minimal counterfactuals; and, over the
// whole space, from atlases, where the policies agree and how their regions and
// rho are distributed. Written as text, Markdown, CSV or JSON (rrcf.compare/1).
#include <optional>
#include <string>
#include <vector>

#include "rrcf/atlas.hpp"
#include "rrcf/names.hpp"
#include "rrcf/policy_file.hpp"
#include "rrcf/search.hpp"
#include "rrcf/spec.hpp"

namespace rrcf {

enum class ComparisonFormat { text, markdown, csv, json };
inline constexpr Named<ComparisonFormat> kComparisonFormatNames[] = {{ComparisonFormat::text, "text"},
                                                                     {ComparisonFormat::markdown, "markdown"},
                                                                     {ComparisonFormat::csv, "csv"},
                                                                     {ComparisonFormat::json, "json"}};
constexpr NameTable<ComparisonFormat> names_of(ComparisonFormat) { return {"format", kComparisonFormatNames}; }

struct ComparedPolicy {
    std::string name;  // a file name, or --name
    PolicyFile file;
};

// One policy's explanation of one seed (what the thesis' tables show).
struct ComparedResult {
    ActionId action = 0;
    std::uint64_t region_size = 0;
    std::optional<Distance> rho;
    CounterfactualStatus status = CounterfactualStatus::unknown;
    // False where rho is the nearest counterfactual on the region's boundary but
    // a nearer state, reached through invalid states, may take another action.
    bool metric_minimal = true;
    std::vector<Counterfactual> minimal;
};

struct ComparedSeed {
    StateIndex state = 0;
    std::vector<ComparedResult> results;  // one per policy, in order
};

// Over every valid state, from one atlas per policy.
struct GlobalComparison {
    std::uint64_t valid_states = 0, agree = 0;  // states where every policy takes one action
    std::vector<StateIndex> changed;            // the first kChangedListed states where they differ
    std::uint64_t changed_count = 0;
    std::vector<std::vector<std::int16_t>> actions;  // of the changed states, per policy
    struct PerPolicy {
        std::uint64_t regions = 0, largest_region = 0, singleton_regions = 0;
        std::vector<std::pair<Distance, std::uint64_t>> rho;  // (rho, states), ascending
        std::uint64_t no_rho = 0;                             // states with no other action in their slice
    };
    std::vector<PerPolicy> policies;
};
inline constexpr std::size_t kChangedListed = 100;

// The global comparison of atlases of one space, in policy order.
GlobalComparison compare_atlases(const std::vector<const Atlas*>& atlases);

struct Comparison {
    const Spec& spec;
    std::vector<ComparedPolicy> policies;
    std::vector<ComparedSeed> seeds;
    std::optional<GlobalComparison> global;
    CfSearch cf_search = CfSearch::region;  // how the seeds' counterfactuals were searched
};

std::string comparison_text(const Comparison& c);
std::string comparison_markdown(const Comparison& c);
std::string comparison_csv(const Comparison& c);  // one row per seed and policy (the seeds only)
std::string comparison_json(const Comparison& c);
std::string write_comparison(ComparisonFormat format, const Comparison& c);

}  // namespace rrcf
