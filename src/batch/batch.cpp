#include "rrcf/batch.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <spdlog/spdlog.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <thread>

#include "batch/batch_files.hpp"
#include "core/threads.hpp"
#include "rrcf/error.hpp"
#include "rrcf/output.hpp"
#include "rrcf/render.hpp"
#include "rrcf/report.hpp"
#include "rrcf/version.hpp"

namespace rrcf {

namespace fs = std::filesystem;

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

namespace {

// A Slurm array task's shard. With --shard-count N the task ID is the shard
// (times the array's step): `--array=0-(N-1)[:S]`, and a rerun of one task
// (`--array=3`) keeps its shard. Without it, only a whole array says what N is:
// more than one task, evenly spaced from MIN to MAX; a one-task or gapped array
// (a rerun) would otherwise compute another shard than the one it reruns.
template <class Number>
Shard slurm_shard(std::size_t id, std::optional<std::size_t> count, const Number& number) {
    const std::size_t step = number("SLURM_ARRAY_TASK_STEP").value_or(1);
    if (step == 0) throw Error("--shard", "SLURM_ARRAY_TASK_STEP is 0");
    const auto whole_array_hint = "give --shard-count N (the batch's shards; the task ID is the shard) or --shard K/N";
    if (count) {
        if (id % step)
            throw Error(
                "--shard",
                "SLURM_ARRAY_TASK_ID " + std::to_string(id) + " is not a multiple of the step " + std::to_string(step),
                "number the array's tasks 0, S, 2S, ...");
        return parse_shard(std::to_string(id / step) + "/" + std::to_string(*count));
    }
    const auto n = number("SLURM_ARRAY_TASK_COUNT");
    if (!n) throw Error("--shard", "SLURM_ARRAY_TASK_COUNT is not set", whole_array_hint);
    const std::size_t min = number("SLURM_ARRAY_TASK_MIN").value_or(0);
    const std::size_t max = number("SLURM_ARRAY_TASK_MAX").value_or(min + (*n - 1) * step);
    if (*n == 1)
        throw Error("--shard", "a job array of one task (a rerun?) does not say how many shards the batch has",
                    whole_array_hint);
    if (id < min || max < min || max - min != (*n - 1) * step || (id - min) % step)
        throw Error("--shard",
                    "the job array (tasks " + std::to_string(min) + ".." + std::to_string(max) + ", " +
                        std::to_string(*n) + " of them, step " + std::to_string(step) +
                        ") is not one whole array (a rerun of some tasks?)",
                    whole_array_hint);
    return parse_shard(std::to_string((id - min) / step) + "/" + std::to_string(*n));
}

}  // namespace

Shard shard_from_environment(std::optional<std::size_t> count) {
    auto number = [](const char* name) -> std::optional<std::size_t> {
        const char* v = std::getenv(name);
        if (!v || !*v) return std::nullopt;
        char* end = nullptr;
        const unsigned long n = std::strtoul(v, &end, 10);
        if (*end) throw Error("--shard", std::string("environment variable ") + name + "='" + v + "' is not a number");
        return n;
    };
    if (const auto id = number("SLURM_ARRAY_TASK_ID")) return slurm_shard(*id, count, number);
    if (const auto index = number("JOB_COMPLETION_INDEX")) {
        if (!count) throw Error("--shard", "JOB_COMPLETION_INDEX needs --shard-count N", "the Job's completions");
        return parse_shard(std::to_string(*index) + "/" + std::to_string(*count));
    }
    throw Error("--shard", "auto found neither SLURM_ARRAY_TASK_ID nor JOB_COMPLETION_INDEX",
                "run inside a Slurm job array or a Kubernetes Indexed Job, or give --shard K/N");
}

namespace {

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
            // At most five redraws a second, and the last bar once.
            const auto now = std::chrono::steady_clock::now();
            if (done == drawn_final_ || (done < total_ && now - last_draw_ < std::chrono::milliseconds(200))) return;
            last_draw_ = now;
            if (done == total_) drawn_final_ = total_;
            const std::size_t width = 30, filled = width * done / total_;
            std::fprintf(stderr, "\r[%s%s] %zu/%zu seeds  %.1f/s  ETA %.0fs ", std::string(filled, '#').c_str(),
                         std::string(width - filled, '.').c_str(), done, total_, rate, eta);
            if (done == total_) std::fprintf(stderr, "\n");
            std::fflush(stderr);
        } else {
            // Off a terminal (a log file, a scheduler's output): a decile at most
            // every kLogEvery, so a short batch logs no progress at all.
            const std::size_t decile = 10 * done / total_;
            const auto now = std::chrono::steady_clock::now();
            if (decile > last_decile_ && now - last_log_ >= kLogEvery) {
                last_decile_ = decile;
                last_log_ = now;
                spdlog::info("{}/{} seeds ({}%), {:.1f} seeds/s, ETA {:.0f}s", done, total_, 10 * decile, rate, eta);
            }
        }
    }

private:
    static constexpr std::chrono::seconds kLogEvery{10};
    bool on_, tty_;
    std::size_t total_, last_decile_ = 0, drawn_final_ = SIZE_MAX;
    std::chrono::steady_clock::time_point start_, last_draw_{}, last_log_ = start_;
};

batch_files::Manifest manifest(const Spec& spec, const PolicyFile& file, const Policy& policy,
                               const std::vector<Seed>& seeds, const BatchOptions& o) {
    batch_files::Manifest m;
    m.tool_version = kVersion;
    m.spec = spec.path;
    m.policy_path = file.path;
    m.policy_sha256 = file.sha256;
    for (const PolicySetting& s : policy.settings())
        if (s.key == "agent") m.agent = s.value;
        else if (s.key == "backend") m.backend = from_name<Backend>(s.value);
    m.mode = o.search.mode;
    m.cf_search = o.search.cf_search;
    m.targets = o.search.targets;
    m.seeds_source = o.seeds_source;
    for (const Seed& s : seeds) m.ids.push_back(s.id);
    m.shard = o.shard;
    return m;
}

void remove_stale_temporaries(const fs::path& dir) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
        const std::string name = e.path().filename().string();
        if (name.size() > 1 && name[0] == '.' && name.find(".tmp.") != std::string::npos) fs::remove(e.path(), ec);
    }
}

// A planted link inside --out: refused, never followed (one message for every file of a batch).
OutputError planted_link(const std::string& path) {
    return OutputError(path, "is a symbolic link", "remove it; rrcf writes a batch's files only inside --out");
}

class AppendFile {
public:
    explicit AppendFile(const std::string& path)
        : fd_(::open(path.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC | O_NOFOLLOW)), path_(path) {
        if (fd_ < 0 && errno == ELOOP) throw planted_link(path);
        if (fd_ < 0) throw OutputError(path, "cannot append to the summary", "check the directory is writable");
    }
    ~AppendFile() { ::close(fd_); }
    // One write per row, so that a crash never tears one; a full disk may (the
    // next --resume writes the summary afresh from the reports).
    void line(const std::string& text) {
        const std::string l = text + "\n";
        if (::write(fd_, l.data(), l.size()) != static_cast<ssize_t>(l.size()))
            throw OutputError(path_, std::string("cannot write: ") + std::strerror(errno ? errno : ENOSPC),
                              "check free disk space");
    }

    // The rows on disk before batch.json says "done".
    void sync() {
        if (::fsync(fd_) != 0)
            throw OutputError(path_, std::string("cannot write: ") + std::strerror(errno), "check free disk space");
    }

private:
    int fd_;
    std::string path_;
};

// An advisory lock on DIR/.lock for the whole run, so that two batches (two
// tasks of a job array given one --out) never write one directory. The file
// names its holder; the kernel drops the lock when the process ends, however.
class DirectoryLock {
public:
    explicit DirectoryLock(const fs::path& dir) : path_((dir / ".lock").string()) {
        // O_NOFOLLOW: a planted link (dangling or not) must not make rrcf create
        // or truncate the file it names.
        fd_ = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
        if (fd_ < 0 && errno == ELOOP) throw planted_link(path_);
        struct stat st {};
        if (fd_ >= 0 && (::fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode))) {
            ::close(fd_);
            throw OutputError(path_, "is not a regular file", "remove it; it is the batch's lock file");
        }
        if (fd_ < 0)
            throw OutputError(dir.string(), std::string("cannot create its lock file: ") + std::strerror(errno),
                              "check the directory is writable");
        if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
            const std::string holder = holder_text();
            ::close(fd_);
            throw Error(dir.string(), "is in use by another rrcf batch" + (holder.empty() ? "" : " (" + holder + ")"),
                        "wait for it to end, or give each shard its own --out and join them with rrcf merge");
        }
        char host[256] = {};
        ::gethostname(host, sizeof host - 1);
        const std::string me = "pid " + std::to_string(::getpid()) + " on " + host + "\n";
        if (::ftruncate(fd_, 0) == 0) (void)!::pwrite(fd_, me.data(), me.size(), 0);
    }
    ~DirectoryLock() { ::close(fd_); }
    DirectoryLock(const DirectoryLock&) = delete;
    DirectoryLock& operator=(const DirectoryLock&) = delete;

private:
    std::string holder_text() const {
        char buf[300] = {};
        const ssize_t n = ::pread(fd_, buf, sizeof buf - 1, 0);
        std::string text(buf, n > 0 ? static_cast<std::size_t>(n) : 0);
        while (!text.empty() && (text.back() == '\n' || text.back() == '\0')) text.pop_back();
        return text;
    }
    std::string path_;
    int fd_ = -1;
};

// One batch run, step by step: the directory, what is done, the seeds left
// (in parallel, committed in seed order), the manifest marked done.
class BatchRun {
public:
    BatchRun(const Spec& spec, const PolicyFile& file, Policy& policy, const std::vector<Seed>& seeds,
             const BatchOptions& o)
        : spec_(spec), file_(file), policy_(policy), o_(o), dir_(o.out_dir),
          manifest_(manifest(spec, file, policy, seeds, o)) {
        for (const Seed& s : seeds)
            if (s.position % o.shard.count == o.shard.index) mine_.push_back(&s);
        done_.resize(mine_.size());
        result_.seeds = mine_.size();
    }

    BatchResult run() {
        prepare_directory();
        if (o_.resume) find_done();
        start_summary();
        explain_pending();
        return finish();
    }

private:
    // Creates --out and locks it, then checks that it is empty or holds this
    // very batch (--resume).
    void prepare_directory() {
        std::error_code ec;
        const std::string manifest_path = (dir_ / "batch.json").string();
        if (fs::exists(dir_) && !fs::is_directory(dir_))
            throw Error(o_.out_dir, "exists and is not a directory", "choose another --out");
        // A directory that holds files but no batch is refused before the lock
        // file would be written into it.
        if (fs::is_directory(dir_) && !fs::is_empty(dir_, ec) && !fs::exists(manifest_path) &&
            !fs::exists(fs::symlink_status(dir_ / ".lock", ec)))  // a planted link is refused by the lock itself
            throw Error(
                o_.out_dir, o_.resume ? "is not a batch directory (no readable batch.json)" : "already exists",
                o_.resume ? "choose another --out" : "pass --resume to continue that batch, or choose another --out");
        fs::create_directories(dir_, ec);
        if (ec)
            throw OutputError(o_.out_dir, "cannot create the output directory: " + ec.message(),
                              "check the path is writable");
        lock_.emplace(dir_);
        bool empty = true;
        for (const auto& e : fs::directory_iterator(dir_, ec)) empty = empty && e.path().filename() == ".lock";
        if (!empty && !o_.resume)
            throw Error(o_.out_dir, "already exists", "pass --resume to continue that batch, or choose another --out");
        if (!empty) {
            if (!fs::is_regular_file(manifest_path))
                throw Error(o_.out_dir, "is not a batch directory (no readable batch.json)", "choose another --out");
            if (const auto key =
                    batch_files::batch_difference(batch_files::read_manifest(manifest_path), manifest_, false))
                throw Error(
                    manifest_path, "holds a different batch (" + *key + ")",
                    "resume with the same spec, policy, --agent, --backend, seeds, mode, --cf-search, --target and "
                    "shard, or "
                    "choose another --out");
        }
        for (const char* sub : {"reports", "errors"}) {
            // A planted link would send every report into the directory it names.
            if (fs::is_symlink(fs::symlink_status(dir_ / sub, ec))) throw planted_link((dir_ / sub).string());
            fs::create_directories(dir_ / sub, ec);
            if (ec || !fs::is_directory(fs::symlink_status(dir_ / sub, ec)))
                throw OutputError((dir_ / sub).string(),
                                  "cannot create the output directory" + (ec ? ": " + ec.message() : std::string()),
                                  "check the path is writable");
        }
        // No other batch holds the lock: what temporary files there are, a crash left.
        for (const char* sub : {"", "reports", "errors"}) remove_stale_temporaries(dir_ / sub);
        write_output(manifest_path, batch_files::manifest_text(manifest_), true);
    }

    void find_done() {
        for (std::size_t i = 0; i < mine_.size(); ++i)
            if (auto row = batch_files::existing_row(dir_, spec_, *mine_[i])) {
                done_[i] = std::move(*row);
                ++result_.resumed;
            }
    }

    // The summary holds the committed prefix; rows are appended in seed order.
    void start_summary() {
        std::string csv = batch_files::summary_csv_header(), jsonl;
        for (; cursor_ < mine_.size() && done_[cursor_]; ++cursor_) {
            csv += batch_files::summary_csv_line(*done_[cursor_]) + "\n";
            jsonl += batch_files::summary_json_line(*done_[cursor_]) + "\n";
        }
        write_output((dir_ / "summary.csv").string(), csv, true);
        write_output((dir_ / "summary.jsonl").string(), jsonl, true);
        summary_csv_.emplace((dir_ / "summary.csv").string());
        summary_jsonl_.emplace((dir_ / "summary.jsonl").string());
    }

    bool interrupted() const { return o_.search.interrupt && o_.search.interrupt->load(); }
    bool stopping() const { return stop_.load() || interrupted(); }

    // The report (or the error record) of one seed, on disk; its summary row.
    // A failure to write leaves the seed without either, for --resume to redo.
    std::optional<batch_files::SummaryRow> explain_seed(const Seed& seed) {
        try {
            return record_seed(seed);
        } catch (const OutputError& e) {
            stop_on(e, "free space, then run the same command with --resume");
            return std::nullopt;
        } catch (const PolicyFailure& e) {
            stop_on(e, "fix the policy, then run the same command with --resume");
            return std::nullopt;
        } catch (const InterruptedError&) {
            return std::nullopt;  // abandoned whole, as an interrupted search
        }
    }

    std::optional<batch_files::SummaryRow> record_seed(const Seed& seed) {
        std::error_code ec;
        const std::string report_path = (dir_ / "reports" / (seed.id + ".json")).string();
        const std::string error_path = (dir_ / "errors" / (seed.id + ".json")).string();
        std::optional<batch_files::SeedError> failure;
        try {
            if (!seed.state) throw Error(o_.seeds_source, seed.line, seed.error);
            if (auto why = invalid_reason(spec_.space, spec_.validity, *seed.state))
                throw Error(o_.seeds_source, seed.line, "the seed state " + *why, "give a valid state");
            const Explanation ex = explain(spec_.space, policy_, *seed.state, o_.search);
            if (ex.stopped == StopReason::interrupted || (ex.walk && ex.walk->stopped == StopReason::interrupted))
                return std::nullopt;  // abandoned whole, recorded by no file
            const std::string report = json_report(
                {spec_, file_, o_.search, ex, o_.region_output, {}, policy_.settings(), false,
                 decision_margin(policy_, spec_, ex.seed, ex.seed_action)});
            // The picture goes in before the report: a seed with a report is done.
            std::optional<PendingOutput> picture = o_.render ? draw(seed, report) : std::nullopt;
            PendingOutput report_file(report_path, true, report);
            if (picture) picture->commit();
            report_file.commit();
            fs::remove(error_path, ec);  // a stale failure of an earlier run
            return batch_files::row_from_explanation(ex, spec_, seed);
        } catch (const OutputError&) {
            throw;
        } catch (const PolicyFailure&) {
            throw;
        } catch (const InterruptedError&) {
            throw;
        } catch (const Error& e) {
            failure = batch_files::seed_error(spec_, seed, e.one_line());
        }
        write_output(error_path, batch_files::seed_error_text(*failure), true);
        fs::remove(report_path, ec);
        return batch_files::row_from_error(*failure);
    }

    // The first write that failed, or the policy failing, stops the batch: no
    // seed is started after it, and the one in flight is recorded by no file.
    void stop_on(const Error& e, const char* hint) {
        std::lock_guard<std::mutex> lock(commit_);
        if (!stop_failure_) {
            stop_failure_ = e;
            stop_hint_ = hint;
            stop_is_output_ = dynamic_cast<const OutputError*>(&e) != nullptr;
        }
        stop_.store(true);
    }

    // The seed's picture, staged; none (and a warning) when this report cannot
    // be drawn. A failure to write it is an OutputError like any other.
    std::optional<PendingOutput> draw(const Seed& seed, const std::string& report) {
        std::string svg;
        try {
            svg = render_svg(spec_, report, {}, seed.id);
        } catch (const Error& e) {
            spdlog::warn("seed {}: no picture: {}", seed.id, e.one_line());
            return std::nullopt;
        }
        return PendingOutput((dir_ / "reports" / (seed.id + ".svg")).string(), true, svg);
    }

    // Records seed i's row and appends every row now complete in seed order.
    void commit(std::size_t i, batch_files::SummaryRow row, ProgressMeter& meter) {
        std::lock_guard<std::mutex> lock(commit_);
        done_[i] = std::move(row);
        ++finished_;
        try {
            for (; !stop_is_output_ && cursor_ < mine_.size() && done_[cursor_]; ++cursor_) {
                summary_jsonl_->line(batch_files::summary_json_line(*done_[cursor_]));
                summary_csv_->line(batch_files::summary_csv_line(*done_[cursor_]));
                if (o_.die_after && ++committed_now_ >= *o_.die_after) ::_exit(137);
            }
        } catch (const OutputError& e) {  // the report is on disk; --resume rewrites the summary from it
            stop_failure_ = e;            // (it wins over a policy failure: the summary is what is torn)
            stop_hint_ = "free space, then run the same command with --resume";
            stop_is_output_ = true;
            stop_.store(true);
        }
        meter.update(finished_);
    }

    void explain_pending() {
        std::vector<std::size_t> pending;
        for (std::size_t i = 0; i < mine_.size(); ++i)
            if (!done_[i]) pending.push_back(i);
        spdlog::info("batch of {} seeds{}: {} to explain, {} already done", mine_.size(),
                     o_.shard.count > 1
                         ? " (shard " + std::to_string(o_.shard.index) + "/" + std::to_string(o_.shard.count) + ")"
                         : "",
                     pending.size(), result_.resumed);
        finished_ = result_.resumed;
        ProgressMeter meter(o_.progress, mine_.size());
        const unsigned jobs = o_.jobs ? o_.jobs : std::max(1u, std::thread::hardware_concurrency());
        tbb::task_arena arena(arena_threads(jobs));
        arena.execute([&] {
            tbb::parallel_for(std::size_t{0}, pending.size(), [&](std::size_t p) {
                if (stopping()) return;  // not started: the next --resume does it
                if (auto row = explain_seed(*mine_[pending[p]])) commit(pending[p], std::move(*row), meter);
            });
        });
        meter.update(finished_);
    }

    BatchResult finish() {
        for (const auto& d : done_)
            if (d) (d->ok() ? result_.ok : result_.failed)++;
        if (stop_failure_) {  // batch.json stays "done": false
            const std::size_t left = result_.seeds - result_.ok - result_.failed;
            const std::string message = stop_failure_->message() + "; the batch stopped with " + std::to_string(left) +
                                        " of " + std::to_string(result_.seeds) + " seeds not done";
            if (stop_is_output_) throw OutputError(stop_failure_->file(), message, stop_hint_);
            throw PolicyFailure(stop_failure_->file(), message, stop_hint_);
        }
        if (interrupted()) {
            result_.interrupted = true;
            return result_;  // batch.json stays "done": false
        }
        result_.policy_evaluations = policy_.counters().evaluations;
        summary_jsonl_->sync();
        summary_csv_->sync();
        manifest_.done = true;
        manifest_.summary =
            batch_files::Manifest::Summary{result_.seeds, result_.ok, result_.failed, result_.policy_evaluations};
        write_output((dir_ / "batch.json").string(), batch_files::manifest_text(manifest_), true);
        return result_;
    }

    const Spec& spec_;
    const PolicyFile& file_;
    Policy& policy_;
    const BatchOptions& o_;
    const fs::path dir_;
    batch_files::Manifest manifest_;
    std::vector<const Seed*> mine_;                             // this shard's seeds
    std::vector<std::optional<batch_files::SummaryRow>> done_;  // by place in mine_
    BatchResult result_;
    std::mutex commit_;
    std::size_t cursor_ = 0, finished_ = 0, committed_now_ = 0;
    std::optional<AppendFile> summary_csv_, summary_jsonl_;
    std::optional<DirectoryLock> lock_;
    std::atomic<bool> stop_{false};
    std::optional<Error> stop_failure_;  // the first failed write or policy failure (guarded by commit_)
    const char* stop_hint_ = "";
    bool stop_is_output_ = false;
};

}  // namespace

BatchResult run_batch(const Spec& spec, const PolicyFile& file, Policy& policy, const std::vector<Seed>& seeds,
                      const BatchOptions& o) {
    return BatchRun(spec, file, policy, seeds, o).run();
}

}  // namespace rrcf
