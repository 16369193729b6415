#include "rrcf/atlas_shard.hpp"

#include <cstring>
#include <filesystem>

#include "report/json_field.hpp"
#include "report/json_text.hpp"
#include "report/npy_writer.hpp"
#include "report/staged_dir.hpp"
#include "rrcf/error.hpp"
#include "rrcf/output.hpp"
#include "rrcf/version.hpp"
#include "util/files.hpp"

namespace rrcf {

namespace fs = std::filesystem;

namespace {

constexpr const char* kShardFile = "atlas-shard.json";
constexpr const char* kActionFile = "action.npy";
constexpr const char* kShardHint = "rerun that shard: rrcf atlas --shard K/N --out DIR --overwrite";

// The whole atlas' action type, so that a merged atlas' action.npy is the single machine's.
npy::IntType action_type(const Spec& spec) {
    return npy::smallest_signed(-1, static_cast<std::int64_t>(spec.actions.size()));
}

std::string action_bytes(const Spec& spec, const AtlasShard& shard) {
    const npy::IntType type = action_type(spec);
    std::string out = npy::header(type.descr, shard.actions.size());
    npy::append_ints(out, type, shard.actions.size(), [&](std::uint64_t i) { return shard.actions[i]; });
    return out;
}

std::string shard_json(const Spec& spec, const AtlasShard& shard, const std::string& action_sha256) {
    const Json j = {{"schema", "rrcf.atlas-shard/1"},
                    {"tool", {{"name", "rrcf"}, {"version", kVersion}}},
                    {"spec", report_json::spec_json(spec)},
                    {"policy", report_json::policy_json(shard.policy, shard.settings)},
                    {"shard", {{"index", shard.index}, {"count", shard.count}}},
                    {"states", spec.space.size},
                    {"first", shard.range.first},
                    {"end", shard.range.end},
                    {"files", {{"action", {{"name", kActionFile}, {"sha256", action_sha256}}}}}};
    std::string out;
    report_json::emit(out, j, 0);
    return out + "\n";
}

// The range's actions from action.npy, exactly the bytes the writer makes for them.
std::vector<std::int16_t> read_actions(const std::string& path, const Spec& spec, const Field& file,
                                       std::uint64_t count) {
    const std::string bytes = files::read(path, kShardHint, std::uint64_t{1} << 40);
    if (files::sha256_of_bytes(bytes) != file.at("sha256").string())
        throw Error(path, "its bytes are not the ones atlas-shard.json records (damaged or replaced)", kShardHint);
    const npy::IntType type = action_type(spec);
    const std::string header = npy::header(type.descr, count);
    if (bytes.size() != header.size() + count * static_cast<std::uint64_t>(type.bytes) ||
        bytes.compare(0, header.size(), header) != 0)
        throw Error(path, "is not the shard's " + std::to_string(count) + " actions of type " + type.descr, kShardHint);
    std::vector<std::int16_t> actions(count);
    const char* data = bytes.data() + header.size();
    for (std::uint64_t i = 0; i < count; ++i) {
        std::int64_t a = 0;
        switch (type.bytes) {
            case 1: a = static_cast<std::int8_t>(data[i]); break;
            default: {
                std::int16_t v;
                std::memcpy(&v, data + 2 * i, 2);  // little-endian, as written (npy_writer.hpp)
                a = v;
            }
        }
        if (a < -1 || a >= static_cast<std::int64_t>(spec.actions.size()))
            throw Error(path,
                        "entry " + std::to_string(i) + " is action " + std::to_string(a) + ", not one of the spec's",
                        kShardHint);
        actions[i] = static_cast<std::int16_t>(a);
    }
    return actions;
}

}  // namespace

AtlasShardRange atlas_shard_range(StateIndex states, std::size_t index, std::size_t count) {
    // The last `states % count` shards are one state longer; no product passes `states`.
    const StateIndex q = states / count, longer_from = count - states % count;
    const auto at = [&](std::size_t k) { return k * q + (k > longer_from ? k - longer_from : 0); };
    return {at(index), at(index + 1)};
}

void write_atlas_shard_dir(const std::string& dir, const Spec& spec, const AtlasShard& shard, bool overwrite) {
    const std::string actions = action_bytes(spec, shard);
    const std::string json = shard_json(spec, shard, files::sha256_of_bytes(actions));
    report::write_dir_whole(dir, overwrite, [&](const fs::path& staging) {
        write_output((staging / kActionFile).string(), actions, false);
        write_output((staging / kShardFile).string(), json, false);
    });
}

bool is_atlas_shard_dir(const std::string& dir) {
    std::error_code ec;
    return fs::is_regular_file(fs::path(dir) / kShardFile, ec);
}

AtlasShard read_atlas_shard_dir(const std::string& dir, const Spec& spec) {
    const std::string path = (fs::path(dir) / kShardFile).string();
    const JsonDocument doc{path, kShardHint};
    const Json root = Field::parse(files::read(path, kShardHint, std::uint64_t{64} << 20), path, kShardHint);
    const Field r(root, "", doc);
    r.expect_schema("rrcf.atlas-shard/1", "atlas shard");
    if (r.at("spec").json() != report_json::spec_json(spec))
        r.at("spec").fail("the shard was made with another spec; give the spec its shards were made with");
    AtlasShard s;
    const Field policy = r.at("policy");
    s.policy = {policy.at("path").string(), policy.at("format").string(), policy.at("sha256").string()};
    if (const auto settings = policy.optional("settings"))
        for (const Field& f : settings->items())
            s.settings.push_back({f.at("key").string(), f.at("value").string(), f.at("from").named<SettingSource>()});
    s.index = r.at("shard").at("index").count();
    s.count = r.at("shard").at("count").count();
    if (s.count == 0 || s.index >= s.count || s.count > spec.space.size)
        r.at("shard").fail("shard " + std::to_string(s.index) + " of " + std::to_string(s.count) + " is no shard");
    if (r.at("states").count() != spec.space.size) r.at("states").fail("is not the spec's state count");
    s.range = atlas_shard_range(spec.space.size, s.index, s.count);
    if (r.at("first").count() != s.range.first || r.at("end").count() != s.range.end)
        r.at("first").fail("the range is not shard " + std::to_string(s.index) + " of " + std::to_string(s.count) +
                           "'s [" + std::to_string(s.range.first) + ", " + std::to_string(s.range.end) + ")");
    const Field action = r.at("files").at("action");
    action.at("name").expect_string(kActionFile);
    s.actions = read_actions((fs::path(dir) / kActionFile).string(), spec, action, s.range.end - s.range.first);
    return s;
}

}  // namespace rrcf
