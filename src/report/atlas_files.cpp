#include "rrcf/atlas_files.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <optional>
#include <span>

#include "report/json_text.hpp"
#include "report/npy_writer.hpp"
#include "report/staged_dir.hpp"
#include "rrcf/decision_margin.hpp"
#include "rrcf/error.hpp"
#include "rrcf/output.hpp"
#include "rrcf/version.hpp"
#include "util/csv.hpp"
#include "util/files.hpp"
#include "util/json_input.hpp"

namespace rrcf {

namespace fs = std::filesystem;

namespace {

constexpr std::uint32_t kNone = Atlas::kNone;

struct Interrupted {};  // an interrupted atlas: its staging directory goes

// DIR as a path whose last part names it ("atlas/" is "atlas").
fs::path directory_path(const std::string& dir) {
    fs::path p = fs::path(dir).lexically_normal();
    if (!p.has_filename() && p.has_parent_path() && p != p.root_path()) p = p.parent_path();
    return p;
}

std::string label(const Spec& spec, ActionId a) { return spec.actions.at(static_cast<std::size_t>(a)); }

Json optional_distance(const std::optional<Distance>& d) { return d ? Json(*d) : Json(nullptr); }

Json region_json(const AtlasInput& in, std::size_t r) {
    const AtlasRegion& g = in.atlas.regions[r];
    return {{"region", r},
            {"action", g.action},
            {"action_label", label(in.spec, g.action)},
            {"size", g.size},
            {"representative", report_json::state_json(in.spec.space, g.representative)},
            {"representative_index", g.representative},
            {"min_rho", optional_distance(g.min_rho)}};
}

// Regions ordered by `before`, the first kAtlasListed; `with_rho`: only regions
// some state of which has a rho (one that cannot be flipped is not fragile).
template <class Before>
Json listed_regions(const AtlasInput& in, Before&& before, bool with_rho) {
    std::vector<std::size_t> order;
    for (std::size_t r = 0; r < in.atlas.regions.size(); ++r)
        if (!with_rho || in.atlas.regions[r].min_rho) order.push_back(r);
    const std::size_t n = std::min(kAtlasListed, order.size());
    std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(n), order.end(), before);
    Json list = Json::array();
    for (std::size_t i = 0; i < n; ++i) list.push_back(region_json(in, order[i]));
    return list;
}

// Region sizes in powers of two: [1, 1], [2, 3], [4, 7], ...
Json size_histogram(const Atlas& atlas) {
    std::map<int, std::uint64_t> bins;
    for (const AtlasRegion& r : atlas.regions) ++bins[63 - __builtin_clzll(r.size)];
    Json out = Json::array();
    for (const auto& [bit, count] : bins)
        out.push_back({{"min", std::uint64_t{1} << bit}, {"max", (std::uint64_t{2} << bit) - 1}, {"regions", count}});
    return out;
}

// What the writer counts as the per-state arrays pass through it.
// Of margin.npy: the valid states with a margin, and those of them tied exactly (margin 0).
struct MarginCounts {
    std::uint64_t with_margin = 0, tied = 0;
};

struct AtlasTotals {
    std::vector<std::uint64_t> per_action;  // valid states of each action
    RhoHistogram rho;
    std::optional<MarginCounts> margins;  // with margin.npy
};

std::string atlas_json(const AtlasInput& in, const AtlasTotals& totals) {
    const Atlas& a = in.atlas;
    const RhoHistogram& histogram = totals.rho;
    const std::vector<std::uint64_t>& per_action = totals.per_action;
    const Json policy = report_json::policy_json(in.policy, in.settings);
    Json actions = Json::array();
    for (std::size_t i = 0; i < per_action.size(); ++i)
        actions.push_back({{"action", i}, {"action_label", in.spec.actions[i]}, {"states", per_action[i]}});
    Json rho = Json::array();
    for (const auto& [d, n] : histogram.counts) rho.push_back({{"rho", d}, {"states", n}});
    // Fragile: the nearest other action, then the smallest region; robust: the reverse.
    const auto rho_of = [&](std::size_t r) { return a.regions[r].min_rho.value_or(~Distance{0}); };
    const auto fragile = [&](std::size_t x, std::size_t y) {
        return std::tuple(rho_of(x), a.regions[x].size, x) < std::tuple(rho_of(y), a.regions[y].size, y);
    };
    const auto robust = [&](std::size_t x, std::size_t y) {
        return std::tuple(rho_of(y), a.regions[y].size, x) < std::tuple(rho_of(x), a.regions[x].size, y);
    };
    Json j = {{"schema", "rrcf.atlas/1"},
              {"tool", {{"name", "rrcf"}, {"version", kVersion}}},
              {"spec", report_json::spec_json(in.spec)},
              {"policy", policy},
              {"states", in.spec.space.size},
              {"valid_states", a.valid_states},
              {"actions", actions},
              {"regions", {{"count", a.regions.size()}, {"sizes", size_histogram(a)}}},
              {"rho", {{"histogram", rho}, {"none", histogram.none}}},
              {"fragile", listed_regions(in, fragile, true)},
              {"robust", listed_regions(in, robust, false)},
              {"files",
               {{"action", "action.npy"},
                {"region", "region.npy"},
                {"rho", "rho.npy"},
                {"nearest", "nearest.npy"},
                {"regions", "regions.csv"}}}};
    if (totals.margins) {
        j["files"]["margin"] = "margin.npy";
        j["margins"] = {{"states", totals.margins->with_margin}, {"tied", totals.margins->tied}};
    }
    std::string out;
    report_json::emit(out, j, 0);
    return out + "\n";
}

void write_regions_csv(const ByteSink& sink, const AtlasInput& in) {
    std::string out = "region,action,action_label,size,representative_index,representative,min_rho\n";
    for (std::size_t r = 0; r < in.atlas.regions.size(); ++r) {
        const AtlasRegion& g = in.atlas.regions[r];
        out += std::to_string(r) + "," + std::to_string(g.action) + "," + csv::cell(label(in.spec, g.action)) + "," +
               std::to_string(g.size) + "," + std::to_string(g.representative) + "," +
               csv::cell(state_text(in.spec.space, g.representative)) + "," +
               (g.min_rho ? std::to_string(*g.min_rho) : "") + "\n";
        if (out.size() >= (1 << 20)) {  // a region a state is possible: never the whole file in memory
            sink(out.data(), out.size());
            out.clear();
        }
    }
    sink(out.data(), out.size());
}

// A file of the staging directory written (and read) at offsets, by several
// threads at once, or appended to by one; `shown` names it in errors (the
// user's --out). With `scratch` it is unlinked at once: it never outlives the
// process. Mode 0644, as every output of rrcf.
class OffsetFile {
public:
    OffsetFile(const fs::path& path, std::string shown, bool scratch) : shown_(std::move(shown)) {
        fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
        if (fd_ < 0) fail(errno, "write");
        if (scratch) ::unlink(path.c_str());
        ::fchmod(fd_, 0644);
    }
    ~OffsetFile() {
        if (fd_ >= 0) ::close(fd_);
    }
    OffsetFile(const OffsetFile&) = delete;
    OffsetFile& operator=(const OffsetFile&) = delete;

    void write(std::uint64_t at, const void* data, std::size_t bytes) const {
        for (std::size_t done = 0; done < bytes;) {
            const ssize_t n =
                ::pwrite(fd_, static_cast<const char*>(data) + done, bytes - done, static_cast<off_t>(at + done));
            if (n < 0 && errno == EINTR) continue;
            if (n <= 0) fail(n < 0 ? errno : ENOSPC, "write");
            done += static_cast<std::size_t>(n);
        }
    }
    void read(std::uint64_t at, void* data, std::size_t bytes) const {
        for (std::size_t done = 0; done < bytes;) {
            const ssize_t n =
                ::pread(fd_, static_cast<char*>(data) + done, bytes - done, static_cast<off_t>(at + done));
            if (n < 0 && errno == EINTR) continue;
            if (n <= 0) fail(n < 0 ? errno : EIO, "read back its scratch");  // short: bytes were lost
            done += static_cast<std::size_t>(n);
        }
    }
    void truncate() const {
        if (::ftruncate(fd_, 0) != 0) fail(errno, "write");
    }
    // Appends at the end of what append wrote (one thread).
    ByteSink appender() {
        return [this](const char* data, std::size_t bytes) {
            write(appended_, data, bytes);
            appended_ += bytes;
        };
    }
    void close() {
        if (fd_ < 0) return;
        const int synced = ::fsync(fd_) != 0 ? errno : 0, closed = ::close(fd_) != 0 ? errno : 0;
        fd_ = -1;
        if (synced || closed) fail(synced ? synced : closed, "write");
    }

private:
    [[noreturn]] void fail(int error, const char* doing) const {
        throw OutputError(shown_, std::string("cannot ") + doing + ": " + std::strerror(error),
                          "check free disk space and permissions");
    }

    std::string shown_;
    int fd_ = -1;
    std::uint64_t appended_ = 0;
};

// The values value(0), value(1), ... of `type`, 64 Ki at a time, at `at` onwards.
template <class Value>
void write_ints_at(const OffsetFile& file, std::uint64_t at, npy::IntType type, std::uint64_t count, Value&& value) {
    std::string bytes;
    constexpr std::uint64_t kChunk = 1 << 16;
    for (std::uint64_t i = 0; i < count; i += kChunk) {
        const std::uint64_t n = std::min(kChunk, count - i);
        bytes.clear();
        npy::append_ints(bytes, type, n, [&](std::uint64_t k) { return value(i + k); });
        file.write(at + i * static_cast<std::uint64_t>(type.bytes), bytes.data(), bytes.size());
    }
}

// The atlas' files as its arrays come: action.npy and nearest.npy in place,
// rho to a scratch file until its type is known (the largest rho), the
// transform's cells to another; the rest at finish().
class AtlasFilesWriter final : public AtlasStream {
public:
    AtlasFilesWriter(const fs::path& dir, const std::string& shown, const Spec& spec, AtlasMargins margins)
        : dir_(dir), shown_(shown), n_(spec.space.size), margins_(std::move(margins)),
          action_type_(npy::smallest_signed(-1, static_cast<std::int64_t>(spec.actions.size()))),
          nearest_type_(npy::smallest_signed(-1, static_cast<std::int64_t>(n_))),
          action_file_(dir / "action.npy", shown, false), nearest_file_(dir / "nearest.npy", shown, false),
          rho_file_(dir / ".rho.scratch", shown, true), transform_file_(dir / ".transform.scratch", shown, true),
          per_action_(spec.actions.size(), 0) {
        const std::string a = npy::header(action_type_.descr, n_), b = npy::header(nearest_type_.descr, n_);
        action_file_.write(0, a.data(), a.size());
        nearest_file_.write(0, b.data(), b.size());
        action_at_ = a.size();
        nearest_at_ = b.size();
        if (margins_) {
            margin_file_.emplace(dir / "margin.npy", shown, false);
            const std::string m = npy::header("<f8", n_);
            margin_file_->write(0, m.data(), m.size());
            margin_at_ = m.size();
        }
    }

    void actions(StateIndex first, const std::int16_t* action, std::size_t count) override {
        for (std::size_t i = 0; i < count; ++i)
            if (action[i] >= 0 && static_cast<std::size_t>(action[i]) < per_action_.size())
                ++per_action_[static_cast<std::size_t>(action[i])];
        write_ints_at(action_file_, action_at_ + first * static_cast<std::uint64_t>(action_type_.bytes), action_type_,
                      count, [&](std::uint64_t i) { return action[i]; });
        if (margins_) write_margins(first, std::span(action, count));
    }
    void rho(StateIndex first, const std::uint32_t* rho, const std::uint32_t* nearest, std::size_t count) override {
        write_ints_at(
            nearest_file_, nearest_at_ + first * static_cast<std::uint64_t>(nearest_type_.bytes), nearest_type_, count,
            [&](std::uint64_t i) { return nearest[i] == kNone ? -1 : static_cast<std::int64_t>(nearest[i]); });
        rho_file_.write(first * sizeof(std::uint32_t), rho, count * sizeof(std::uint32_t));
    }
    void write_scratch(std::uint64_t offset, const void* data, std::size_t bytes) override {
        transform_file_.write(offset, data, bytes);
    }
    void read_scratch(std::uint64_t offset, void* data, std::size_t bytes) override {
        transform_file_.read(offset, data, bytes);
    }
    // Its pages leave the page cache now, never written back to the disk.
    void drop_scratch() override { transform_file_.truncate(); }

    // The rest, once the regions are labelled: region.npy, rho.npy,
    // regions.csv, atlas.json; with `regions_rho`, the regions' min_rho first.
    void finish(const AtlasInput& in, std::vector<AtlasRegion>* regions_rho, const std::function<bool()>& stop) {
        const auto check = [&] {
            if (stop()) throw Interrupted{};
        };
        const Atlas& a = in.atlas;
        write_array(
            "region.npy", npy::smallest_signed(-1, static_cast<std::int64_t>(a.regions.size())),
            [&](std::uint64_t s) { return a.region[s] == kNone ? -1 : static_cast<std::int64_t>(a.region[s]); });
        check();
        RhoCounter counter;
        for_each_rho([&](std::uint64_t s, std::uint32_t rho) {
            if (a.region[s] == kNone) return;
            counter.add(rho);
            if (regions_rho) (*regions_rho)[a.region[s]].offer_rho(rho);
        });
        const AtlasTotals totals{per_action_, counter.histogram(),
                                 margins_ ? std::optional(margin_counts_) : std::nullopt};
        const std::int64_t max_rho = totals.rho.counts.empty() ? 0 : totals.rho.counts.back().first;
        check();
        std::vector<std::uint32_t> buffer;
        std::uint64_t buffered = 0;  // the first state in `buffer`
        write_array("rho.npy", npy::smallest_signed(-2, max_rho), [&](std::uint64_t s) -> std::int64_t {
            if (s >= buffered + buffer.size()) read_rho(buffered = s, buffer);
            const std::uint32_t rho = buffer[s - buffered];
            return a.region[s] == kNone ? -1 : rho == kNone ? -2 : rho;
        });
        check();
        write_file("regions.csv", [&](const ByteSink& sink) { write_regions_csv(sink, in); });
        const std::string json = atlas_json(in, totals);
        write_file("atlas.json", [&](const ByteSink& sink) { sink(json.data(), json.size()); });
        action_file_.close();
        nearest_file_.close();
        if (margin_file_) margin_file_->close();
    }

private:
    // The margins of states [first, first + actions.size()), a chunk at a time, little-endian doubles in place.
    void write_margins(StateIndex first, std::span<const std::int16_t> actions) {
        static_assert(std::endian::native == std::endian::little);
        constexpr std::size_t kChunk = 1 << 16;
        std::vector<double> out;
        for (std::size_t i = 0; i < actions.size(); i += kChunk) {
            const std::size_t n = std::min(kChunk, actions.size() - i);
            out.assign(n, 0.0);
            margins_(first + i, actions.subspan(i, n), out);
            for (std::size_t k = 0; k < n; ++k)
                if (actions[i + k] >= 0 && !std::isnan(out[k])) {
                    ++margin_counts_.with_margin;
                    margin_counts_.tied += out[k] == 0;
                }
            margin_file_->write(margin_at_ + (first + i) * sizeof(double), out.data(), n * sizeof(double));
        }
    }

    // One file of the directory, whole: produce(sink) writes its bytes.
    template <class Produce>
    void write_file(const char* name, Produce&& produce) const {
        OffsetFile file(dir_ / name, shown_, false);
        produce(file.appender());
        file.close();
    }
    // One array file: value(s) for every state, s ascending.
    template <class Value>
    void write_array(const char* name, npy::IntType type, Value&& value) const {
        write_file(name, [&](const ByteSink& sink) { npy::write_ints(sink, type, n_, value); });
    }
    // rho of states from `first`, a megabyte's worth, into `buffer`.
    void read_rho(std::uint64_t first, std::vector<std::uint32_t>& buffer) const {
        buffer.resize(std::min<std::uint64_t>(1 << 18, n_ - first));
        rho_file_.read(first * sizeof(std::uint32_t), buffer.data(), buffer.size() * sizeof(std::uint32_t));
    }
    template <class Body>
    void for_each_rho(Body&& body) const {
        std::vector<std::uint32_t> buffer;
        for (std::uint64_t s = 0; s < n_; s += buffer.size()) {
            read_rho(s, buffer);
            for (std::size_t i = 0; i < buffer.size(); ++i) body(s + i, buffer[i]);
        }
    }

    fs::path dir_;
    std::string shown_;
    std::uint64_t n_;
    AtlasMargins margins_;
    npy::IntType action_type_, nearest_type_;
    OffsetFile action_file_, nearest_file_, rho_file_, transform_file_;
    std::optional<OffsetFile> margin_file_;
    std::uint64_t margin_at_ = 0;
    MarginCounts margin_counts_;
    std::uint64_t action_at_ = 0, nearest_at_ = 0;
    std::vector<std::uint64_t> per_action_;
};

}  // namespace

namespace {

// What an atlas directory (rrcf.atlas/1) or an atlas shard's (rrcf.atlas-shard/1)
// holds; --overwrite replaces nothing else.
constexpr const char* kAtlasFileNames[] = {"atlas.json",  "action.npy",  "region.npy", "rho.npy",
                                           "nearest.npy", "regions.csv", "margin.npy", "atlas-shard.json"};

// Why DIR is not an atlas that --overwrite may replace (empty when it is one,
// or empty): a directory of other files is never removed.
std::string not_an_atlas(const fs::path& dir) {
    std::error_code ec;
    bool any = false;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
        any = true;
        const std::string name = e.path().filename().string();
        const bool known = std::any_of(std::begin(kAtlasFileNames), std::end(kAtlasFileNames),
                                       [&](const char* n) { return name == n; });
        if (!known || !e.is_regular_file() || e.is_symlink()) return "it holds '" + name + "', which no atlas has";
    }
    if (ec) return "it cannot be listed (" + ec.message() + ")";
    if (!any) return {};
    const bool shard = fs::exists(dir / "atlas-shard.json", ec);  // described by its own file
    const std::string file = shard ? "atlas-shard.json" : "atlas.json";
    try {
        const Json j = json_input::parse(files::read((dir / file).string(), "", std::uint64_t{64} << 20));
        if (!j.is_object() || j.value("schema", "") != (shard ? "rrcf.atlas-shard/1" : "rrcf.atlas/1"))
            return "its " + file + " is not an rrcf atlas's";
    } catch (const std::exception&) {
        return "it has no readable " + file;
    }
    return {};
}

}  // namespace

AtlasMargins atlas_margins(Policy& policy, const Spec& spec, std::size_t batch) {
    batch = std::max<std::size_t>(batch, 1);
    AtlasMargins margins = [&policy, &spec, batch](StateIndex first, std::span<const std::int16_t> actions,
                                                   std::span<double> out) {
        std::vector<StateIndex> states;
        std::vector<ActionId> chosen;
        for (std::size_t i = 0; i < actions.size(); i += batch) {
            const std::size_t n = std::min(batch, actions.size() - i);
            states.resize(n);
            chosen.resize(n);
            for (std::size_t k = 0; k < n; ++k) {
                states[k] = first + i + k;
                chosen[k] = actions[i + k];
            }
            if (!decision_margins(policy, spec, states, chosen, out.subspan(i, n)))
                throw Error("--margins", "the policy gives only actions, no scores to take a margin of",
                            "margins are a network's (ONNX): drop --margins for a table or a program");
        }
    };
    const std::int16_t first_action = 0;
    double probe = 0;  // refused now, before any work, where the policy has no scores
    margins(0, std::span(&first_action, 1), std::span(&probe, 1));
    return margins;
}

void check_atlas_dir(const std::string& dir, bool overwrite) {
    const fs::path target = directory_path(dir);
    std::error_code ec;
    const auto status = fs::symlink_status(target, ec);
    if (fs::exists(status) && !overwrite)
        throw OutputError(dir, "already exists", "pass --overwrite to replace it, or choose another --out");
    if (fs::exists(status) && !fs::is_directory(status))
        throw OutputError(dir, fs::is_symlink(status) ? "is a symbolic link" : "exists and is not a directory",
                          "choose another --out");
    if (fs::exists(status))
        if (const std::string why = not_an_atlas(target); !why.empty())
            throw OutputError(dir, "is not an atlas rrcf wrote (" + why + "), so --overwrite will not remove it",
                              "choose another --out, or remove it yourself");
    const fs::path parent = target.has_parent_path() ? target.parent_path() : fs::path(".");
    if (!fs::is_directory(parent, ec))
        throw OutputError(dir, "its parent directory does not exist", "create it first, or choose another --out");
    if (::access(parent.c_str(), W_OK) != 0)
        throw OutputError(dir, "its parent directory is not writable", "choose another --out");
}

namespace report {

void write_dir_whole(const std::string& dir, bool overwrite, const std::function<void(const fs::path&)>& fill) {
    check_atlas_dir(dir, overwrite);
    const fs::path target = directory_path(dir);
    std::error_code ec;
    const bool exists = fs::exists(fs::symlink_status(target, ec));
    const fs::path parent = target.has_parent_path() ? target.parent_path() : fs::path(".");
    const std::string tag = "." + target.filename().string() + ".rrcf-" + std::to_string(::getpid());
    const fs::path staging = parent / (tag + ".partial"), old = parent / (tag + ".old");
    fs::remove_all(staging, ec);
    if (!fs::create_directory(staging, ec))
        throw OutputError(dir, "cannot create a directory beside it (" + ec.message() + ")",
                          "check that its parent exists and is writable");
    try {
        fill(staging);
        if (exists) fs::rename(target, old);
        fs::rename(staging, target, ec);
        if (ec) {
            if (exists) fs::rename(old, target);
            throw fs::filesystem_error("rename", staging, target, ec);
        }
    } catch (const fs::filesystem_error& e) {
        fs::remove_all(staging, ec);
        throw OutputError(dir, std::string("cannot put the directory in place (") + e.code().message() + ")",
                          "check the permissions of its directory");
    } catch (...) {
        fs::remove_all(staging, ec);
        throw;
    }
    fs::remove_all(old, ec);
}

}  // namespace report

bool write_atlas_dir(const std::string& dir, const AtlasInput& in, bool overwrite, const std::atomic<bool>* interrupt) {
    const auto stop = [&] { return interrupt && interrupt->load(); };
    try {
        report::write_dir_whole(dir, overwrite, [&](const fs::path& staging) {
            const Atlas& a = in.atlas;
            AtlasFilesWriter writer(staging, dir, in.spec, in.margins);
            writer.actions(0, a.action.data(), a.action.size());
            writer.rho(0, a.rho.data(), a.nearest.data(), a.rho.size());
            writer.finish(in, nullptr, stop);
            if (stop()) throw Interrupted{};  // the last moment before DIR is put in place
        });
    } catch (const Interrupted&) {
        return false;
    }
    return true;
}

Atlas write_streamed_atlas_dir(const std::string& dir, const AtlasSource& source, bool overwrite,
                               const std::function<Atlas(AtlasStream&)>& compute, const std::atomic<bool>* interrupt) {
    Atlas atlas;
    const auto stop = [&] { return atlas.interrupted || (interrupt && interrupt->load()); };
    try {
        report::write_dir_whole(dir, overwrite, [&](const fs::path& staging) {
            AtlasFilesWriter writer(staging, dir, source.spec, source.margins);
            atlas = compute(writer);
            if (stop()) throw Interrupted{};
            writer.finish({source.spec, source.policy, source.settings, atlas, source.margins}, &atlas.regions, stop);
            if (stop()) throw Interrupted{};
        });
    } catch (const Interrupted&) {
        atlas.interrupted = true;  // nothing was put in place
    }
    return atlas;
}

}  // namespace rrcf
