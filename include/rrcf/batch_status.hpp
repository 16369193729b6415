#pragma once
// rrcf status: how far batch directories (shards of a cluster run, or a tree
// of them) have got, read from their files alone: for each, its shard, and of
// that shard's seeds how many have a report (done), an error record (failed)
// or neither (pending), and whether the batch marked itself finished.
#include <cstddef>
#include <string>
#include <vector>

#include "rrcf/batch.hpp"
#include "rrcf/names.hpp"

namespace rrcf {

enum class StatusFormat { text, json };
inline constexpr Named<StatusFormat> kStatusFormatNames[] = {{StatusFormat::text, "text"},
                                                             {StatusFormat::json, "json"}};
constexpr NameTable<StatusFormat> names_of(StatusFormat) { return {"format", kStatusFormatNames}; }

struct BatchStatus {
    std::string dir;
    Shard shard;
    std::size_t seeds = 0, done = 0, failed = 0, pending = 0;
    bool finished = false;  // batch.json says "done": every seed of the shard was explained or failed
};

// Each path is a batch directory (it holds batch.json), or a directory whose
// subdirectories are (a results tree: results/shard-*), listed in name order.
// Throws rrcf::Error naming a path that is neither, or whose batch.json is damaged.
std::vector<BatchStatus> batch_status(const std::vector<std::string>& paths);

// One line per directory and a total, for a person; or rrcf.status/1 JSON.
std::string write_status(StatusFormat format, const std::vector<BatchStatus>& statuses);

}  // namespace rrcf
