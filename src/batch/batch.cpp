#include "rrcf/batch.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <spdlog/spdlog.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <thread>

#include "batch/batch_files.hpp"
#include "rrcf/error.hpp"
#include "rrcf/output.hpp"
#include "rrcf/render.hpp"
#include "rrcf/report.hpp"
#include "rrcf/version.hpp"

namespace rrcf {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

Shard parse_shard(const std::string& text) {
    const auto slash = text.find('/');
    Shard s;
    try {
        if (slash == std::string::npos) throw std::invalid_argument("no slash");
        std::size_t used = 0;
        s.index = std::stoul(text.substr(0, slash), &used);
        if (used != slash) throw std::invalid_argument("index");
        s.count = std::stoul(text.substr(slash + 1), &used);
        if (used != text.size() - slash - 1) throw std::invalid_argument("count");
    } catch (const std::exception&) {
        throw Error("--shard", "'" + text + "' is not of the form K/N", "e.g. --shard 0/4, or --shard auto");
    }
    if (s.count == 0 || s.index >= s.count)
        throw Error("--shard", "shard " + text + " does not exist", "K runs from 0 to N-1");
    return s;
}

Shard shard_from_environment(std::optional<std::size_t> count) {
    auto number = [](const char* name) -> std::optional<std::size_t> {
        const char* v = std::getenv(name);
        if (!v || !*v) return std::nullopt;
        char* end = nullptr;
        const unsigned long n = std::strtoul(v, &end, 10);
        if (*end) throw Error("--shard", std::string("environment variable ") + name + "='" + v + "' is not a number");
        return n;
    };
    if (const auto id = number("SLURM_ARRAY_TASK_ID")) {
        const auto n = count ? count : number("SLURM_ARRAY_TASK_COUNT");
        if (!n) throw Error("--shard", "SLURM_ARRAY_TASK_COUNT is not set", "pass --shard-count N");
        const std::size_t min = number("SLURM_ARRAY_TASK_MIN").value_or(0);
        if (*id < min) throw Error("--shard", "SLURM_ARRAY_TASK_ID is below SLURM_ARRAY_TASK_MIN");
        return parse_shard(std::to_string(*id - min) + "/" + std::to_string(*n));
    }
    if (const auto index = number("JOB_COMPLETION_INDEX")) {
        if (!count) throw Error("--shard", "JOB_COMPLETION_INDEX needs --shard-count N", "the Job's completions");
        return parse_shard(std::to_string(*index) + "/" + std::to_string(*count));
    }
    throw Error("--shard", "auto found neither SLURM_ARRAY_TASK_ID nor JOB_COMPLETION_INDEX",
                "run inside a Slurm job array or a Kubernetes Indexed Job, or give --shard K/N");
}

namespace {

// What one seed became: its summary row and the file that backs it.
struct Done {
    Json row;
    bool ok = false;
};

class ProgressMeter {
public:
    ProgressMeter(Progress mode, std::size_t total)
        : on_(mode != Progress::quiet && total > 0), tty_(::isatty(STDERR_FILENO)), total_(total),
          start_(std::chrono::steady_clock::now()) {}
    void update(std::size_t done) {
        if (!on_) return;
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
        const double rate = s > 0 ? static_cast<double>(done) / s : 0;
        const double eta = rate > 0 ? static_cast<double>(total_ - done) / rate : 0;
        if (tty_) {
            const std::size_t width = 30, filled = width * done / total_;
            std::fprintf(stderr, "\r[%s%s] %zu/%zu seeds  %.1f/s  ETA %.0fs ", std::string(filled, '#').c_str(),
                         std::string(width - filled, '.').c_str(), done, total_, rate, eta);
            if (done == total_) std::fprintf(stderr, "\n");
            std::fflush(stderr);
        } else {
            const std::size_t decile = 10 * done / total_;
            if (decile > last_decile_) {
                last_decile_ = decile;
                spdlog::info("{}/{} seeds ({}%), {:.1f} seeds/s, ETA {:.0f}s", done, total_, 10 * decile, rate, eta);
            }
        }
    }

private:
    bool on_, tty_;
    std::size_t total_, last_decile_ = 0;
    std::chrono::steady_clock::time_point start_;
};

Json manifest(const Spec& spec, const PolicyFile& file, const std::vector<Seed>& seeds, const BatchOptions& o) {
    Json ids = Json::array();
    for (const Seed& s : seeds) ids.push_back(s.id);
    Json m;
    m["schema"] = "rrcf.batch/1";
    m["tool"] = {{"name", "rrcf"}, {"version", kVersion}};
    m["spec"] = spec.path;
    m["policy"] = {{"path", file.path}, {"sha256", file.sha256}};
    m["mode"] = to_string(o.search.mode);
    m["cf_search"] = to_string(o.search.cf_search);
    m["targets"] = o.search.targets;
    m["seeds"] = {{"source", o.seeds_source}, {"count", seeds.size()}, {"ids", ids}};
    m["shard"] = {{"index", o.shard.index}, {"count", o.shard.count}};
    m["done"] = false;
    return m;
}

// Checks a resumed directory holds this very batch.
void check_same_batch(const Json& on_disk, const Json& ours, const std::string& path) {
    for (const char* key : {"spec", "policy", "mode", "cf_search", "targets", "seeds", "shard"}) {
        Json a = on_disk.value(key, Json()), b = ours[key];
        if (a.is_object()) a.erase("source");
        if (b.is_object()) b.erase("source");
        if (a != b)
            throw Error(path, std::string("holds a different batch (its ") + key + " differs)",
                        "resume with the same spec, policy, seeds, mode, --cf-search, --target and shard, or choose "
                        "another --out");
    }
}

void remove_stale_temporaries(const fs::path& dir) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
        const std::string name = e.path().filename().string();
        if (name.size() > 1 && name[0] == '.' && name.find(".tmp.") != std::string::npos) fs::remove(e.path(), ec);
    }
}

class AppendFile {
public:
    explicit AppendFile(const std::string& path) : fd_(::open(path.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC)) {
        if (fd_ < 0) throw Error(path, "cannot append to the summary", "check the directory is writable");
    }
    ~AppendFile() { ::close(fd_); }
    void line(const std::string& text) {  // one write per row, so a crash never tears one
        const std::string l = text + "\n";
        if (::write(fd_, l.data(), l.size()) != static_cast<ssize_t>(l.size()))
            throw Error("summary", "write failed", "check free disk space");
    }

private:
    int fd_;
};

}  // namespace

BatchResult run_batch(const Spec& spec, const PolicyFile& file, Policy& policy, const std::vector<Seed>& seeds,
                      const BatchOptions& o) {
    const fs::path dir(o.out_dir);
    const std::string manifest_path = (dir / "batch.json").string();
    Json m = manifest(spec, file, seeds, o);
    std::error_code ec;
    if (fs::exists(dir)) {
        if (!fs::is_directory(dir)) throw Error(o.out_dir, "exists and is not a directory", "choose another --out");
        if (!o.resume && !fs::is_empty(dir, ec))
            throw Error(o.out_dir, "already exists", "pass --resume to continue that batch, or choose another --out");
        if (o.resume && !fs::is_empty(dir, ec)) {
            const auto on_disk = batch_files::read_json(manifest_path);
            if (!on_disk)
                throw Error(o.out_dir, "is not a batch directory (no readable batch.json)", "choose another --out");
            check_same_batch(*on_disk, m, manifest_path);
        }
    }
    fs::create_directories(dir / "reports", ec);
    fs::create_directories(dir / "errors", ec);
    if (ec) throw Error(o.out_dir, "cannot create the output directory: " + ec.message(), "check the path is writable");
    for (const char* sub : {"", "reports", "errors"}) remove_stale_temporaries(dir / sub);
    write_output(manifest_path, m.dump(2) + "\n", true);

    // This shard's seeds, and those already done on disk (resume).
    std::vector<const Seed*> mine;
    for (const Seed& s : seeds)
        if (s.position % o.shard.count == o.shard.index) mine.push_back(&s);
    std::vector<std::optional<Done>> done(mine.size());
    BatchResult result;
    result.seeds = mine.size();
    for (std::size_t i = 0; i < mine.size() && o.resume; ++i) {
        if (auto row = batch_files::existing_row(dir, *mine[i])) {
            done[i] = Done{*row, batch_files::row_ok(*row)};
            ++result.resumed;
        }
    }

    // The summary holds the committed prefix; rows are appended in seed order.
    std::size_t cursor = 0;
    std::string csv = batch_files::summary_csv_header(), jsonl;
    while (cursor < mine.size() && done[cursor]) {
        csv += batch_files::summary_csv_line(done[cursor]->row) + "\n";
        jsonl += done[cursor]->row.dump() + "\n";
        ++cursor;
    }
    write_output((dir / "summary.csv").string(), csv, true);
    write_output((dir / "summary.jsonl").string(), jsonl, true);
    AppendFile summary_csv((dir / "summary.csv").string()), summary_jsonl((dir / "summary.jsonl").string());

    std::vector<std::size_t> pending;
    for (std::size_t i = 0; i < mine.size(); ++i)
        if (!done[i]) pending.push_back(i);
    spdlog::info(
        "batch of {} seeds{}: {} to explain, {} already done", mine.size(),
        o.shard.count > 1 ? " (shard " + std::to_string(o.shard.index) + "/" + std::to_string(o.shard.count) + ")" : "",
        pending.size(), result.resumed);

    std::mutex commit;
    std::size_t committed_now = 0, finished = result.resumed;
    ProgressMeter meter(o.progress, mine.size());
    auto interrupted = [&] { return o.search.interrupt && o.search.interrupt->load(); };
    auto explain_one = [&](std::size_t i) {
        if (interrupted()) return;  // not started: the next --resume does it
        const Seed& seed = *mine[i];
        std::error_code ec;
        Done d;
        try {
            if (!seed.state) throw Error(o.seeds_source, seed.line, seed.error);
            if (auto why = invalid_reason(spec.space, spec.validity, *seed.state))
                throw Error(o.seeds_source, seed.line, "the seed state " + *why, "give a valid state");
            const Explanation ex = explain(spec.space, policy, *seed.state, o.search);
            if (ex.stopped == StopReason::interrupted || (ex.walk && ex.walk->stopped == StopReason::interrupted))
                return;  // abandoned whole, recorded by no file
            const std::string report = json_report({spec, file, o.search, ex, o.region_output, {}});
            write_output((dir / "reports" / (seed.id + ".json")).string(), report, true);
            fs::remove(dir / "errors" / (seed.id + ".json"), ec);  // a stale failure of an earlier run
            if (o.render) {
                try {
                    write_output((dir / "reports" / (seed.id + ".svg")).string(), render_svg(spec, report, {}, seed.id),
                                 true);
                } catch (const Error& e) {
                    spdlog::warn("seed {}: no picture: {}", seed.id, e.one_line());
                }
            }
            d.row = batch_files::row_from_report(Json::parse(report), seed);
        } catch (const Error& e) {
            const Json err = batch_files::error_record(spec, seed, e.one_line());
            write_output((dir / "errors" / (seed.id + ".json")).string(), err.dump(2) + "\n", true);
            fs::remove(dir / "reports" / (seed.id + ".json"), ec);
            d.row = batch_files::row_from_error(err);
        }
        d.ok = batch_files::row_ok(d.row);
        std::lock_guard<std::mutex> lock(commit);
        done[i] = std::move(d);
        ++finished;
        while (cursor < mine.size() && done[cursor]) {
            summary_csv.line(batch_files::summary_csv_line(done[cursor]->row));
            summary_jsonl.line(done[cursor]->row.dump());
            ++cursor;
            ++committed_now;
            if (o.die_after && committed_now >= *o.die_after) ::_exit(137);
        }
        meter.update(finished);
    };
    const unsigned jobs = o.jobs ? o.jobs : std::max(1u, std::thread::hardware_concurrency());
    tbb::task_arena arena(static_cast<int>(jobs));
    arena.execute(
        [&] { tbb::parallel_for(std::size_t{0}, pending.size(), [&](std::size_t p) { explain_one(pending[p]); }); });
    meter.update(finished);
    if (interrupted()) {
        result.interrupted = true;
        for (const auto& d : done)
            if (d) (d->ok ? result.ok : result.failed)++;
        return result;  // batch.json stays "done": false
    }

    for (const auto& d : done) (d->ok ? result.ok : result.failed)++;
    result.policy_evaluations = policy.counters().evaluations;
    m["done"] = true;
    m["summary"] = {
        {"seeds", result.seeds},
        {"ok", result.ok},
        {"failed", result.failed},
        {"policy_evaluations", result.policy_evaluations ? Json(*result.policy_evaluations) : Json(nullptr)}};
    write_output(manifest_path, m.dump(2) + "\n", true);
    return result;
}

}  // namespace rrcf
