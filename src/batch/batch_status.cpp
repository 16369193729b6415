#include "rrcf/batch_status.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>

#include "batch/batch_files.hpp"
#include "rrcf/error.hpp"
#include "util/utf8.hpp"

namespace rrcf {

namespace fs = std::filesystem;

namespace {

BatchStatus status_of(const fs::path& dir) {
    const batch_files::Manifest m = batch_files::read_manifest((dir / "batch.json").string());
    BatchStatus s;
    s.dir = dir.string();
    s.shard = m.shard;
    s.finished = m.done;
    std::error_code ec;
    for (std::size_t i = m.shard.index; i < m.ids.size(); i += m.shard.count) {
        ++s.seeds;
        if (fs::is_regular_file(dir / "reports" / (m.ids[i] + ".json"), ec))
            ++s.done;
        else if (fs::is_regular_file(dir / "errors" / (m.ids[i] + ".json"), ec))
            ++s.failed;
        else
            ++s.pending;
    }
    return s;
}

// The batch directories a path names: itself, or its subdirectories that are.
std::vector<fs::path> batch_dirs(const std::string& path) {
    const fs::path p(path);
    std::error_code ec;
    if (fs::is_regular_file(p / "batch.json", ec)) return {p};
    if (!fs::is_directory(p, ec))
        throw Error(path, "no such directory", "give batch directories (--out of rrcf batch)");
    std::vector<fs::path> found;
    for (const auto& e : fs::directory_iterator(p, ec))
        if (e.is_directory() && fs::is_regular_file(e.path() / "batch.json", ec)) found.push_back(e.path());
    if (found.empty())
        throw Error(path, "is not a batch directory and holds none (no batch.json in it or its subdirectories)",
                    "give batch directories (--out of rrcf batch), or the directory that holds them");
    std::sort(found.begin(), found.end());
    return found;
}

struct Totals {
    std::size_t seeds = 0, done = 0, failed = 0, pending = 0, unfinished = 0;
};

Totals totals(const std::vector<BatchStatus>& statuses) {
    Totals t;
    for (const BatchStatus& s : statuses) {
        t.seeds += s.seeds, t.done += s.done, t.failed += s.failed, t.pending += s.pending;
        t.unfinished += !s.finished;
    }
    return t;
}

std::string counts(std::size_t seeds, std::size_t done, std::size_t failed, std::size_t pending) {
    return std::to_string(seeds) + (seeds == 1 ? " seed: " : " seeds: ") + std::to_string(done) + " done, " +
           std::to_string(failed) + " failed, " + std::to_string(pending) + " pending";
}

}  // namespace

std::vector<BatchStatus> batch_status(const std::vector<std::string>& paths) {
    std::vector<BatchStatus> out;
    for (const std::string& path : paths)
        for (const fs::path& dir : batch_dirs(path)) out.push_back(status_of(dir));
    return out;
}

namespace {

std::string status_text(const std::vector<BatchStatus>& statuses) {
    std::size_t width = 0;
    for (const BatchStatus& s : statuses) width = std::max(width, s.dir.size());
    std::string out;
    for (const BatchStatus& s : statuses) {
        std::string dir = s.dir;
        dir.resize(width, ' ');
        out += dir + "  shard " + std::to_string(s.shard.index) + "/" + std::to_string(s.shard.count) + "  " +
               counts(s.seeds, s.done, s.failed, s.pending) + (s.finished ? "; finished\n" : "; not finished\n");
    }
    const Totals t = totals(statuses);
    out += "total: " + std::to_string(statuses.size()) + (statuses.size() == 1 ? " directory, " : " directories, ") +
           counts(t.seeds, t.done, t.failed, t.pending) + "; " + std::to_string(t.unfinished) + " not finished\n";
    return utf8::printable(out, "\n");  // directory names are the user's, shown as they are safe to print
}

std::string status_json(const std::vector<BatchStatus>& statuses) {
    nlohmann::ordered_json dirs = nlohmann::ordered_json::array();
    for (const BatchStatus& s : statuses)
        dirs.push_back({{"dir", s.dir},
                        {"shard", {{"index", s.shard.index}, {"count", s.shard.count}}},
                        {"seeds", s.seeds},
                        {"done", s.done},
                        {"failed", s.failed},
                        {"pending", s.pending},
                        {"finished", s.finished}});
    const Totals t = totals(statuses);
    const nlohmann::ordered_json j = {{"schema", "rrcf.status/1"},
                                      {"directories", dirs},
                                      {"total",
                                       {{"directories", statuses.size()},
                                        {"seeds", t.seeds},
                                        {"done", t.done},
                                        {"failed", t.failed},
                                        {"pending", t.pending},
                                        {"not_finished", t.unfinished}}}};
    return j.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n";
}

}  // namespace

std::string write_status(StatusFormat format, const std::vector<BatchStatus>& statuses) {
    switch (format) {
        case StatusFormat::text: return status_text(statuses);
        case StatusFormat::json: return status_json(statuses);
    }
    return {};
}

}  // namespace rrcf
