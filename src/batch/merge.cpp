// rrcf merge: shard directories -> one batch directory, as if unsharded.
#include <filesystem>
#include <fstream>
#include <map>

#include "batch/batch_files.hpp"
#include "rrcf/batch.hpp"
#include "rrcf/error.hpp"
#include "rrcf/output.hpp"

namespace rrcf {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

void merge_batches(const std::vector<std::string>& dirs, const std::string& out_dir) {
    if (dirs.empty()) throw Error("merge", "no shard directories given", "rrcf merge DIR... --out DIR");
    std::error_code ec;
    if (fs::exists(out_dir) && !(fs::is_directory(out_dir) && fs::is_empty(out_dir, ec)))
        throw Error(out_dir, "already exists", "merge into a new directory");

    std::optional<Json> first;
    struct Row {
        Json row;
        std::string dir;
    };
    std::map<std::size_t, Row> rows;  // by position
    for (const std::string& dir : dirs) {
        const std::string manifest_path = (fs::path(dir) / "batch.json").string();
        const auto m = batch_files::read_json(manifest_path);
        if (!m || m->value("schema", "") != "rrcf.batch/1")
            throw Error(dir, "is not a batch directory (no readable batch.json)",
                        "give the --out directories of rrcf batch");
        if (!m->value("done", false))
            throw Error(dir, "is an unfinished batch", "finish it with rrcf batch --resume first");
        if (!first) {
            first = m;
        } else {
            for (const char* key : {"spec", "policy", "mode", "seeds"})
                if ((*m)[key] != (*first)[key])
                    throw Error(manifest_path, std::string("comes from another batch (its ") + key + " differs)",
                                "merge shards of one seed list, spec and policy");
        }
        std::ifstream in(fs::path(dir) / "summary.jsonl");
        std::string line;
        for (int lineno = 1; std::getline(in, line); ++lineno) {
            if (line.empty()) continue;
            Json row;
            try {
                row = Json::parse(line);
            } catch (const Json::exception&) {
                throw Error((fs::path(dir) / "summary.jsonl").string(), lineno, "not a summary row",
                            "was the shard finished?");
            }
            const std::size_t pos = row["position"].get<std::size_t>();
            if (auto it = rows.find(pos); it != rows.end())
                throw Error(
                    dir, "seed '" + row["id"].get<std::string>() + "' appears twice (also in " + it->second.dir + ")",
                    "merge each shard once");
            rows[pos] = {row, dir};
        }
    }
    const Json& ids = (*first)["seeds"]["ids"];
    for (std::size_t p = 0; p < ids.size(); ++p)
        if (!rows.count(p))
            throw Error(
                out_dir, "seed '" + ids[p].get<std::string>() + "' is missing from every shard",
                "run and merge shard " + std::to_string(p % (*first)["shard"]["count"].get<std::size_t>()) + " too");

    fs::create_directories(fs::path(out_dir) / "reports");
    fs::create_directories(fs::path(out_dir) / "errors");
    std::string csv = batch_files::summary_csv_header(), jsonl;
    std::size_t ok = 0, failed = 0;
    for (const auto& [pos, r] : rows) {
        const std::string id = r.row["id"].get<std::string>();
        const bool report = r.row["action"].is_string();
        const fs::path rel = fs::path(report ? "reports" : "errors") / (id + ".json");
        fs::copy_file(fs::path(r.dir) / rel, fs::path(out_dir) / rel, fs::copy_options::overwrite_existing, ec);
        if (ec) throw Error((fs::path(r.dir) / rel).string(), "cannot copy: " + ec.message(), "is the shard complete?");
        csv += batch_files::summary_csv_line(r.row) + "\n";
        jsonl += r.row.dump() + "\n";
        (batch_files::row_ok(r.row) ? ok : failed)++;
    }
    write_output((fs::path(out_dir) / "summary.csv").string(), csv, true);
    write_output((fs::path(out_dir) / "summary.jsonl").string(), jsonl, true);
    Json m = *first;
    m["shard"] = {{"index", 0}, {"count", 1}};
    m["summary"] = {{"seeds", rows.size()}, {"ok", ok}, {"failed", failed}, {"policy_evaluations", nullptr}};
    write_output((fs::path(out_dir) / "batch.json").string(), m.dump(2) + "\n", true);
}

}  // namespace rrcf
