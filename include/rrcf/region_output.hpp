#pragma once
// How much of a region (and its boundary) a report lists.
#include <algorithm>
#include <cstdint>
#include <optional>

#include "rrcf/names.hpp"

namespace rrcf {

// automatic: list up to kListLimit states, summarize above; summary: sizes,
// and the first kSummaryListLimit of each counterfactual list; list: everything;
// mask: as summary, with the region written beside as a uint8 mask and the
// minimal counterfactuals as their state indices.
enum class RegionOutput { automatic, list, summary, mask };
inline constexpr Named<RegionOutput> kRegionOutputNames[] = {{RegionOutput::automatic, "auto"},
                                                             {RegionOutput::list, "list"},
                                                             {RegionOutput::summary, "summary"},
                                                             {RegionOutput::mask, "mask"}};
constexpr NameTable<RegionOutput> names_of(RegionOutput) { return {"value", kRegionOutputNames}; }

inline constexpr std::uint64_t kListLimit = 100'000;
// How many states of a counterfactual list (minimal, each target's) a summary,
// a mask, or an automatic report past kListLimit writes; the report gives the
// total beside it.
inline constexpr std::uint64_t kSummaryListLimit = 100;
// How many lines of each list a text report prints on a terminal unless asked
// for the list (--region-output list).
inline constexpr std::uint64_t kScreenfulLimit = 20;

// How many of a counterfactual list of `size` states a report writes.
inline std::uint64_t counterfactual_limit(RegionOutput output, std::uint64_t size) {
    switch (output) {
        case RegionOutput::list: return size;
        case RegionOutput::automatic: return size <= kListLimit ? size : kSummaryListLimit;
        case RegionOutput::summary:
        case RegionOutput::mask: return std::min(size, kSummaryListLimit);
    }
    return size;
}

// The boundary list the search should keep for a region output (nullopt: all).
inline std::optional<std::uint64_t> boundary_limit(RegionOutput output) {
    switch (output) {
        case RegionOutput::list: return std::nullopt;
        case RegionOutput::automatic: return kListLimit;
        case RegionOutput::summary:
        case RegionOutput::mask: return 0;
    }
    return std::nullopt;
}

}  // namespace rrcf
