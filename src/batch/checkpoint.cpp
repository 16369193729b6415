// A checkpoint file: a first line naming the format, a line with the SHA-256 of
// every byte after it, one line of JSON with the key and the scalars, then the
// arrays as little-endian 64-bit words, each with its length in front. A bit
// flipped anywhere after the magic (the header's seed action included) fails
// the checksum.
#include "rrcf/checkpoint.hpp"

#include "report/json_field.hpp"

#include <bit>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "rrcf/error.hpp"
#include "rrcf/output.hpp"
#include "util/files.hpp"
#include "util/json_input.hpp"

namespace rrcf {

namespace {

constexpr const char* kMagic = "rrcf.checkpoint/2";
constexpr const char* kOldMagic = "rrcf.checkpoint/1";
const char* const kHint = "give a file written by rrcf explain --checkpoint";

// The words are copied in host order, which the format says is little-endian:
// a big-endian build would write files no other machine reads right.
static_assert(std::endian::native == std::endian::little, "the checkpoint format is little-endian");

class Body {
public:
    void word(std::uint64_t w) { bytes_.append(reinterpret_cast<const char*>(&w), sizeof w); }
    void words(const std::vector<std::uint64_t>& v) {
        word(v.size());
        bytes_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(std::uint64_t));
    }
    void counterfactuals(const std::vector<Counterfactual>& list) {
        word(list.size());
        for (const Counterfactual& c : list) {
            word(c.state);
            word(static_cast<std::uint64_t>(static_cast<std::int64_t>(c.action)));
            word(c.distance);
        }
    }
    const std::string& bytes() const { return bytes_; }

private:
    std::string bytes_;
};

class BodyReader {
public:
    BodyReader(std::string_view bytes, const std::string& path) : bytes_(bytes), path_(path) {}
    std::uint64_t word() {
        if (bytes_.size() - at_ < sizeof(std::uint64_t)) damaged("it ends early");
        std::uint64_t w;
        std::memcpy(&w, bytes_.data() + at_, sizeof w);
        at_ += sizeof w;
        return w;
    }
    std::vector<std::uint64_t> words() {
        const std::uint64_t n = word();
        if (n > (bytes_.size() - at_) / sizeof(std::uint64_t)) damaged("an array runs past its end");
        std::vector<std::uint64_t> v(n);
        std::memcpy(v.data(), bytes_.data() + at_, n * sizeof(std::uint64_t));
        at_ += n * sizeof(std::uint64_t);
        return v;
    }
    std::vector<Counterfactual> counterfactuals() {
        const std::uint64_t n = word();
        if (n > (bytes_.size() - at_) / (3 * sizeof(std::uint64_t))) damaged("a list runs past its end");
        std::vector<Counterfactual> list(n);
        for (Counterfactual& c : list) {
            c.state = word();
            c.action = static_cast<ActionId>(static_cast<std::int64_t>(word()));
            c.distance = word();
        }
        return list;
    }
    void finish() const {
        if (at_ != bytes_.size()) damaged("it has bytes after its end");
    }
    [[noreturn]] void damaged(const std::string& what) const {
        throw Error(path_, "damaged checkpoint: " + what, "write it again with rrcf explain --checkpoint");
    }

private:
    std::string_view bytes_;
    std::size_t at_ = 0;
    const std::string& path_;
};

template <class T>
std::optional<T> json_optional(const Json& j) {
    return j.is_null() ? std::nullopt : std::optional<T>(j.get<T>());
}

std::optional<StopReason> stop_reason(const Json& j) {
    const auto name = json_optional<std::string>(j);
    if (!name) return std::nullopt;
    const auto reason = from_name<StopReason>(*name);
    if (!reason) throw std::invalid_argument("an unknown stop reason '" + *name + "'");
    return reason;
}

// SearchClaims in the header, field by field: its name, how it is written and
// how it is read back, side by side (a field added to SearchClaims is one row).
struct ClaimField {
    const char* name;
    Json (*write)(const SearchClaims& c);
    void (*read)(const Json& j, SearchClaims& c);
};
const ClaimField kClaimFields[] = {
    {"nearest", [](const SearchClaims& c) { return optional_json(c.nearest); },
     [](const Json& j, SearchClaims& c) { c.nearest = json_optional<Distance>(j); }},
    {"cut_below", [](const SearchClaims& c) { return Json(c.cut_below); },
     [](const Json& j, SearchClaims& c) { c.cut_below = j.get<Distance>(); }},
    {"truncated", [](const SearchClaims& c) { return Json(c.truncated); },
     [](const Json& j, SearchClaims& c) { c.truncated = j.get<bool>(); }},
    {"cut_stop", [](const SearchClaims& c) { return c.cut_stop ? Json(to_string(*c.cut_stop)) : Json(nullptr); },
     [](const Json& j, SearchClaims& c) { c.cut_stop = stop_reason(j); }},
    {"nearest_invalid", [](const SearchClaims& c) { return optional_json(c.nearest_invalid); },
     [](const Json& j, SearchClaims& c) { c.nearest_invalid = json_optional<Distance>(j); }},
};

Json key_json(const CheckpointKey& k) {
    return {{"spec_sha256", k.spec_sha256},
            {"policy_sha256", k.policy_sha256},
            {"sidecar_sha256", k.sidecar_sha256},
            {"observation", k.observation},
            {"agent", k.agent.empty() ? Json(nullptr) : Json(k.agent)},
            {"seed", k.seed},
            {"mode", k.mode},
            {"max_distance", optional_json(k.max_distance)},
            {"max_depth", optional_json(k.max_depth)}};
}

// The first part of the key that differs, said for a person (with both values
// where they mean something to one).
std::optional<std::string> key_difference(const Json& saved, const CheckpointKey& expected) {
    const Json now = key_json(expected);
    struct Part {
        const char* name;
        const char* what;
        bool show_values;
    };
    const Part parts[] = {
        {"spec_sha256", "the spec file differs", false},
        {"policy_sha256", "the policy file differs", false},
        {"sidecar_sha256", "the policy's side-car differs", false},
        {"observation", "the observation flags differ", false},
        {"agent", "it is for another --agent", true},
        {"seed", "it is for another seed state", true},
        {"mode", "it is for another --mode", true},
        {"max_distance", "it is for another --max-distance", true},
        {"max_depth", "it is for another --max-depth", true},
    };
    for (const Part& p : parts) {
        // A key written only by later versions (agent) is null when absent.
        const bool optional = std::string_view(p.name) == "agent";
        if (saved.contains(p.name) ? saved[p.name] == now[p.name] : optional && now[p.name].is_null()) continue;
        std::string detail = p.what;
        if (p.show_values)
            detail += " (" + (saved.contains(p.name) ? saved[p.name].dump() : std::string("none")) + ", not " +
                      now[p.name].dump() + ")";
        return detail;
    }
    return std::nullopt;
}

}  // namespace

CheckpointKey checkpoint_key(const Spec& spec, const PolicyFile& policy, const PolicyOptions& policy_options,
                             StateIndex seed, const SearchOptions& search) {
    CheckpointKey k;
    k.spec_sha256 = spec.path.empty() ? "" : files::sha256(spec.path);
    k.policy_sha256 = policy.sha256;
    if (is_computed(policy) && std::filesystem::exists(sidecar_path(policy.path)))
        k.sidecar_sha256 = files::sha256(sidecar_path(policy.path));
    const ObservationConfig& o = policy_options.observation;
    k.observation = "input=" + o.input.value_or("") + " output=" + o.output.value_or("") +
                    " encoding=" + (o.encoding ? to_string(*o.encoding) : "") +
                    " action_from=" + (o.action_from ? to_string(*o.action_from) : "");
    if (const auto agent = agent_index(spec, policy_options.agent); agent && !spec.agents.empty())
        k.agent = spec.agents[*agent];
    k.seed = seed;
    k.mode = to_string(search.mode);
    k.max_distance = search.max_distance;
    k.max_depth = search.max_depth;
    return k;
}

void write_checkpoint(const std::string& path, const CheckpointKey& key, const Continuation& c, bool overwrite) {
    Body body;
    body.words(c.visited);
    body.word(c.queue.size());
    for (const Continuation::Bucket& b : c.queue) {
        body.word(b.distance);
        body.words(b.entries);
    }
    body.words(c.unfinished);
    body.words(c.region.data());
    body.counterfactuals(c.boundary);
    body.counterfactuals(c.minimal);

    Json head;
    head["key"] = key_json(key);
    head["seed_action"] = c.seed_action;
    head["visited_dense"] = c.visited_dense;
    head["current"] = c.current;
    head["unfinished_nearest"] = optional_json(c.unfinished_nearest);
    head["space_size"] = c.region.universe();
    head["region_dense"] = c.region.dense();
    head["boundary_listed"] = c.boundary_listed;
    head["boundary_size"] = c.boundary_size;
    for (const ClaimField& f : kClaimFields) head[f.name] = f.write(c.claims);
    head["stats"] = {{"visited", c.stats.visited},
                     {"opened", c.stats.opened},
                     {"policy_queries", c.stats.policy_queries},
                     {"elapsed_s", c.stats.elapsed_s}};
    head["body_bytes"] = body.bytes().size();
    const std::string rest = head.dump() + "\n" + body.bytes();
    const std::string first = std::string(kMagic) + "\nsha256:" + files::sha256_of_bytes(rest) + "\n";
    write_output_streamed(path, overwrite, [&](const ByteSink& sink) {
        sink(first.data(), first.size());
        sink(rest.data(), rest.size());
    });
}

namespace {

// The scalars of the header line (the key is checked before).
void read_head(const Json& head, Continuation& c) {
    c.seed_action = head.at("seed_action").get<ActionId>();
    c.visited_dense = head.at("visited_dense").get<bool>();
    c.current = head.at("current").get<Distance>();
    c.unfinished_nearest = json_optional<Distance>(head.at("unfinished_nearest"));
    c.boundary_listed = head.at("boundary_listed").get<bool>();
    c.boundary_size = head.at("boundary_size").get<std::uint64_t>();
    for (const ClaimField& f : kClaimFields) f.read(head.at(f.name), c.claims);
    const Json& stats = head.at("stats");
    c.stats.visited = stats.at("visited").get<std::uint64_t>();
    c.stats.opened = stats.at("opened").get<std::uint64_t>();
    c.stats.policy_queries = stats.at("policy_queries").get<std::uint64_t>();
    c.stats.elapsed_s = stats.at("elapsed_s").get<double>();
}

// The arrays of the body, in the order write_checkpoint wrote them.
void read_body(std::string_view body, const Json& head, const std::string& path, Continuation& c) {
    BodyReader in(body, path);
    c.visited = in.words();
    const std::uint64_t buckets = in.word();
    if (buckets > body.size() / (2 * sizeof(std::uint64_t))) in.damaged("a queue runs past its end");
    c.queue.resize(buckets);
    for (Continuation::Bucket& b : c.queue) {
        b.distance = in.word();
        b.entries = in.words();
    }
    c.unfinished = in.words();
    const bool region_dense = head.at("region_dense").get<bool>();
    std::vector<std::uint64_t> region = in.words();
    c.boundary = in.counterfactuals();
    c.minimal = in.counterfactuals();
    in.finish();
    // Its universe is checked against the space on resuming.
    c.region = StateSet::from_parts(head.at("space_size").get<StateIndex>(), region_dense, std::move(region));
}

// The header line and the body, once the checksum over both holds.
std::pair<std::string_view, std::string_view> checked_parts(const std::string& text, const std::string& path) {
    const std::size_t line1 = text.find('\n');
    if (line1 != std::string::npos && text.compare(0, line1, kOldMagic) == 0)
        throw Error(path, "a checkpoint of an older rrcf (format 1)", "explain again with --checkpoint");
    if (line1 == std::string::npos || text.compare(0, line1, kMagic) != 0)
        throw Error(path, "not an rrcf checkpoint", kHint);
    const std::size_t line2 = text.find('\n', line1 + 1);
    const std::string_view sum(text.data() + line1 + 1, line2 == std::string::npos ? 0 : line2 - line1 - 1);
    if (line2 == std::string::npos || !sum.starts_with("sha256:"))
        throw Error(path, "damaged checkpoint: no checksum line", kHint);
    const std::string_view rest(text.data() + line2 + 1, text.size() - line2 - 1);
#ifndef FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION  // the fuzzer explores what lies behind the checksum
    if (sum.substr(7) != files::sha256_of_bytes(rest))
        throw Error(path, "damaged checkpoint: its bytes do not match its checksum",
                    "write it again with rrcf explain --checkpoint");
#endif
    const std::size_t line3 = rest.find('\n');
    if (line3 == std::string_view::npos) throw Error(path, "damaged checkpoint: no header", kHint);
    return {rest.substr(0, line3), rest.substr(line3 + 1)};
}

}  // namespace

Continuation read_checkpoint(const std::string& path, const CheckpointKey& expected) {
    // A checkpoint holds the visited set (2^36 states: 8 GiB), so no 1 GiB cap.
    const std::string text = files::read(path, kHint, ~std::uint64_t{0});
    const auto [header, body] = checked_parts(text, path);
    const std::optional<Mode> mode = from_name<Mode>(expected.mode);
    if (!mode) throw Error(path, "checkpoint for an unknown mode '" + expected.mode + "'", kHint);
    Continuation c;
    c.mode = *mode;
    c.seed = expected.seed;
    c.max_distance = expected.max_distance;
    c.max_depth = expected.max_depth;
    try {
        const Json head = json_input::parse(header);
        if (head.at("body_bytes").get<std::uint64_t>() != body.size())
            throw Error(path, "damaged checkpoint: its body is not of the size its header gives", kHint);
        if (auto differs = key_difference(head.at("key"), expected))
            throw Error(path, "checkpoint made for another question: " + *differs,
                        "resume with the spec, policy, --state, --mode and bounds it was written with");
        read_head(head, c);
        read_body(body, head, path, c);
    } catch (const std::invalid_argument& e) {
        throw Error(path, std::string("damaged checkpoint: ") + e.what(), kHint);
    } catch (const json_input::Refused& e) {
        throw Error(path, std::string("damaged checkpoint header: ") + e.what(), kHint);
    } catch (const nlohmann::json::exception& e) {
        throw Error(path, std::string("damaged checkpoint header: ") + e.what(), kHint);
    }
    return c;
}

}  // namespace rrcf
