#include "rrcf/atlas_files.hpp"

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <map>

#include "report/json_text.hpp"
#include "report/npy_writer.hpp"
#include "rrcf/error.hpp"
#include "rrcf/output.hpp"
#include "rrcf/version.hpp"
#include "util/csv.hpp"

namespace rrcf {

namespace fs = std::filesystem;

namespace {

constexpr std::uint32_t kNone = Atlas::kNone;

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

}  // namespace

std::string atlas_json(const AtlasInput& in, const RhoHistogram& histogram) {
    const Atlas& a = in.atlas;
    Json policy = {{"path", in.policy.path}, {"format", in.policy.format}, {"sha256", in.policy.sha256}};
    for (const PolicySetting& s : in.settings)
        policy["settings"].push_back({{"key", s.key}, {"value", s.value}, {"from", to_string(s.source)}});
    std::vector<std::uint64_t> per_action(in.spec.actions.size(), 0);
    for (std::int16_t act : a.action)
        if (act >= 0) ++per_action[static_cast<std::size_t>(act)];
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

namespace {

// One array file: value(s) for every state.
template <class Value>
void write_array(const fs::path& path, npy::IntType type, std::uint64_t n, Value&& value) {
    write_output_streamed(path.string(), false, [&](const ByteSink& sink) { npy::write_ints(sink, type, n, value); });
}

void write_files(const fs::path& dir, const AtlasInput& in) {
    const Atlas& a = in.atlas;
    const std::uint64_t n = a.action.size();
    const RhoHistogram histogram = rho_histogram(a);  // ascending: its last is the largest rho
    const std::int64_t max_rho = histogram.counts.empty() ? 0 : histogram.counts.back().first;
    write_array(dir / "action.npy", npy::smallest_signed(-1, static_cast<std::int64_t>(in.spec.actions.size())), n,
                [&](std::uint64_t s) { return a.action[s]; });
    write_array(dir / "region.npy", npy::smallest_signed(-1, static_cast<std::int64_t>(a.regions.size())), n,
                [&](std::uint64_t s) { return a.region[s] == kNone ? -1 : static_cast<std::int64_t>(a.region[s]); });
    write_array(dir / "rho.npy", npy::smallest_signed(-2, max_rho), n, [&](std::uint64_t s) -> std::int64_t {
        return a.action[s] < 0 ? -1 : a.rho[s] == kNone ? -2 : a.rho[s];
    });
    write_array(dir / "nearest.npy", npy::smallest_signed(-1, static_cast<std::int64_t>(n)), n,
                [&](std::uint64_t s) { return a.nearest[s] == kNone ? -1 : static_cast<std::int64_t>(a.nearest[s]); });
    write_output_streamed((dir / "regions.csv").string(), false,
                          [&](const ByteSink& sink) { write_regions_csv(sink, in); });
    write_output((dir / "atlas.json").string(), atlas_json(in, histogram), false);
}

}  // namespace

void check_atlas_dir(const std::string& dir, bool overwrite) {
    const fs::path target = fs::path(dir).lexically_normal();
    std::error_code ec;
    const auto status = fs::symlink_status(target, ec);
    if (fs::exists(status) && !overwrite)
        throw OutputError(dir, "already exists", "pass --overwrite to replace it, or choose another --out");
    if (fs::exists(status) && !fs::is_directory(status))
        throw OutputError(dir, "exists and is not a directory", "choose another --out");
    const fs::path parent = target.has_parent_path() ? target.parent_path() : fs::path(".");
    if (!fs::is_directory(parent, ec))
        throw OutputError(dir, "its parent directory does not exist", "create it first, or choose another --out");
    if (::access(parent.c_str(), W_OK) != 0)
        throw OutputError(dir, "its parent directory is not writable", "choose another --out");
}

void write_atlas_dir(const std::string& dir, const AtlasInput& in, bool overwrite) {
    check_atlas_dir(dir, overwrite);
    const fs::path target = fs::path(dir).lexically_normal();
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
        write_files(staging, in);
        if (exists) fs::rename(target, old);
        fs::rename(staging, target);
    } catch (const fs::filesystem_error& e) {
        fs::remove_all(staging, ec);
        throw OutputError(dir, std::string("cannot put the atlas in place (") + e.code().message() + ")",
                          "check the permissions of its directory");
    } catch (...) {
        fs::remove_all(staging, ec);
        throw;
    }
    fs::remove_all(old, ec);
}

}  // namespace rrcf
