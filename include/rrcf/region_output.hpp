#pragma once
// How much of a region (and its boundary) a report lists.
#include <cstdint>
#include <optional>

#include "rrcf/names.hpp"

namespace rrcf {

// automatic: list up to kListLimit states, summarize above; summary: sizes only;
// list: everything; mask: sizes, with the region written beside as a uint8 mask.
enum class RegionOutput { automatic, list, summary, mask };
inline constexpr Named<RegionOutput> kRegionOutputNames[] = {{RegionOutput::automatic, "auto"},
                                                             {RegionOutput::list, "list"},
                                                             {RegionOutput::summary, "summary"},
                                                             {RegionOutput::mask, "mask"}};
constexpr NameTable<RegionOutput> names_of(RegionOutput) { return {"value", kRegionOutputNames}; }

inline constexpr std::uint64_t kListLimit = 100'000;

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
