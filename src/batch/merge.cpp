// rrcf merge: shard directories -> one batch directory, as if unsharded.
// Every file read is validated; the output is built in a temporary directory
// beside --out and renamed into place, so a failed merge leaves no --out.
#include <stdlib.h>

#include <filesystem>
#include <map>
#include <sstream>

#include "batch/batch_files.hpp"
#include "rrcf/batch.hpp"
#include "rrcf/error.hpp"
#include "rrcf/output.hpp"
#include "util/files.hpp"

namespace rrcf {

namespace fs = std::filesystem;
using batch_files::Manifest;
using batch_files::SummaryRow;

namespace {

const char* const kMergeHint = "give the --out directories of rrcf batch";

struct ShardDir {
    std::string dir;
    Manifest manifest;
};

// A finished shard of the same batch as `first` (when given).
ShardDir read_shard(const std::string& dir, const Manifest* first) {
    const std::string path = (fs::path(dir) / "batch.json").string();
    if (!fs::is_regular_file(path)) throw Error(dir, "is not a batch directory (no batch.json)", kMergeHint);
    ShardDir s{dir, batch_files::read_manifest(path)};
    if (!s.manifest.done) throw Error(dir, "is an unfinished batch", "finish it with rrcf batch --resume first");
    if (first)
        if (const auto key = batch_files::batch_difference(s.manifest, *first, true))
            throw Error(path, "comes from another batch (" + *key + ")",
                        "merge shards of one seed list, spec, policy, mode, --cf-search and --target");
    return s;
}

struct Row {
    SummaryRow row;
    std::string dir;
};

void read_rows(const ShardDir& shard, const Manifest& first, std::map<std::size_t, Row>& rows) {
    const std::string path = (fs::path(shard.dir) / "summary.jsonl").string();
    std::istringstream in(files::read(path, kMergeHint));
    std::string line;
    for (int lineno = 1; std::getline(in, line); ++lineno) {
        if (line.empty()) continue;
        SummaryRow row = batch_files::read_summary_line(line, path, lineno);
        if (row.position >= first.ids.size() || first.ids[row.position] != row.id)
            throw Error(path, lineno,
                        "seed '" + row.id + "' is not at position " + std::to_string(row.position) +
                            " of the batch's seed list",
                        "was the shard written by rrcf batch?");
        if (row.position % first.shard.count != shard.manifest.shard.index)
            throw Error(path, lineno,
                        "seed '" + row.id + "' does not belong to shard " + std::to_string(shard.manifest.shard.index),
                        "merge each shard's own directory");
        if (auto it = rows.find(row.position); it != rows.end())
            throw Error(shard.dir, "seed '" + row.id + "' appears twice (also in " + it->second.dir + ")",
                        "merge each shard once");
        rows[row.position] = {std::move(row), shard.dir};
    }
}

// The report or error record behind a row, checked to be that seed's, as text.
std::string seed_file(const Row& r, const fs::path& rel) {
    const std::string path = (fs::path(r.dir) / rel).string();
    const std::string text = files::read(path, "is the shard complete?");
    if (r.row.has_report()) {
        const StoredReport report = read_report(text, spec_from_report(text, path), path);
        if (report.stats.visited != r.row.visited || report.region_size != r.row.region_size)
            throw Error(path, "does not match its summary row", "rerun the shard");
    } else if (batch_files::read_seed_error(text, path).id != r.row.id) {
        throw Error(path, "is the error record of another seed", "rerun the shard");
    }
    return text;
}

// A new directory beside `out_dir`, removed unless released.
class StagingDir {
public:
    explicit StagingDir(const std::string& out_dir) {
        const fs::path target = fs::absolute(out_dir).lexically_normal();
        std::string pattern = (target.parent_path() / ("." + target.filename().string() + ".tmp.XXXXXX")).string();
        if (!::mkdtemp(pattern.data()))
            throw Error(out_dir, "cannot create the output directory", "check the path is writable");
        path_ = pattern;
    }
    ~StagingDir() {
        std::error_code ec;
        if (!path_.empty()) fs::remove_all(path_, ec);
    }
    const fs::path& path() const { return path_; }
    void commit(const std::string& out_dir) {
        std::error_code ec;
        fs::remove(out_dir, ec);  // an empty directory, checked before
        fs::rename(path_, out_dir, ec);
        if (ec)
            throw Error(out_dir, "cannot move the merged batch into place: " + ec.message(),
                        "check the path is writable");
        path_.clear();
    }

private:
    fs::path path_;
};

}  // namespace

void merge_batches(const std::vector<std::string>& dirs, const std::string& out_dir) {
    if (dirs.empty()) throw Error("merge", "no shard directories given", "rrcf merge DIR... --out DIR");
    std::error_code ec;
    if (fs::exists(out_dir) && !(fs::is_directory(out_dir) && fs::is_empty(out_dir, ec)))
        throw Error(out_dir, "already exists", "merge into a new directory");

    std::vector<ShardDir> shards;
    for (const std::string& dir : dirs)
        shards.push_back(read_shard(dir, shards.empty() ? nullptr : &shards[0].manifest));
    const Manifest& first = shards[0].manifest;
    std::map<std::size_t, Row> rows;  // by position
    for (const ShardDir& s : shards) read_rows(s, first, rows);
    for (std::size_t p = 0; p < first.ids.size(); ++p)
        if (!rows.count(p))
            throw Error(out_dir, "seed '" + first.ids[p] + "' is missing from every shard",
                        "run and merge shard " + std::to_string(p % first.shard.count) + " too");

    StagingDir staging(out_dir);
    fs::create_directories(staging.path() / "reports");
    fs::create_directories(staging.path() / "errors");
    std::string csv = batch_files::summary_csv_header(), jsonl;
    std::size_t ok = 0, failed = 0;
    for (const auto& [pos, r] : rows) {
        const fs::path rel = fs::path(r.row.has_report() ? "reports" : "errors") / (r.row.id + ".json");
        write_output((staging.path() / rel).string(), seed_file(r, rel), false);
        csv += batch_files::summary_csv_line(r.row) + "\n";
        jsonl += batch_files::summary_json_line(r.row) + "\n";
        (r.row.ok() ? ok : failed)++;
    }
    write_output((staging.path() / "summary.csv").string(), csv, true);
    write_output((staging.path() / "summary.jsonl").string(), jsonl, true);
    Manifest m = first;
    m.shard = {0, 1};
    m.summary = Manifest::Summary{rows.size(), ok, failed, std::nullopt};
    write_output((staging.path() / "batch.json").string(), batch_files::manifest_text(m), true);
    staging.commit(out_dir);
}

}  // namespace rrcf
