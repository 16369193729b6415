#include "batch/batch_files.hpp"

#include <spdlog/spdlog.h>

#include <set>

#include "report/json_field.hpp"
#include "rrcf/error.hpp"
#include "rrcf/version.hpp"
#include "util/csv.hpp"
#include "util/files.hpp"

namespace rrcf::batch_files {

namespace fs = std::filesystem;

namespace {

const char* const kBatchHint = "give a directory written by rrcf batch";
// metric_minimal beside rho: false where rho is the nearest boundary state but a
// nearer state (reached through invalid states) may take another action.
const char* const kColumns[] = {
    "id",      "position", "state",   "action",         "region_size", "rho",   "metric_minimal",
    "minimal", "complete", "visited", "policy_queries", "elapsed_s",   "status"};

std::string seed_id(const Field& f) {
    const std::string id = f.string();
    if (!is_safe_seed_id(id)) f.fail("'" + id + "' is not a safe seed id (letters, digits, '.', '_', '-')");
    return id;
}

std::string state_cells(const Spec& spec, StateIndex s) {
    std::string cells;
    for (std::size_t j = 0; j < spec.space.factors.size(); ++j)
        cells += (j ? "," : "") + value_text(spec.space.factors[j], position(spec.space, s, j));
    return cells;
}

Json row_json(const SummaryRow& r) {
    Json row;
    row["id"] = r.id;
    row["position"] = r.position;
    row["state"] = r.state;
    row["action"] = optional_json(r.action);
    row["region_size"] = optional_json(r.region_size);
    row["rho"] = optional_json(r.rho);
    row["metric_minimal"] = optional_json(r.metric_minimal);
    row["minimal"] = optional_json(r.minimal);
    row["complete"] = optional_json(r.complete);
    row["visited"] = optional_json(r.visited);
    row["policy_queries"] = optional_json(r.policy_queries);
    row["elapsed_s"] = optional_json(r.elapsed_s);
    row["status"] = r.status;
    return row;
}

Json manifest_json(const Manifest& m) {
    Json j;
    j["schema"] = "rrcf.batch/1";
    j["tool"] = {{"name", "rrcf"}, {"version", m.tool_version}};
    j["spec"] = m.spec;
    j["policy"] = {{"path", m.policy_path}, {"sha256", m.policy_sha256}};
    if (m.agent) j["policy"]["agent"] = *m.agent;
    if (m.backend) j["policy"]["backend"] = to_string(*m.backend);
    j["mode"] = to_string(m.mode);
    if (m.cf_search) j["cf_search"] = to_string(*m.cf_search);
    if (m.targets) j["targets"] = *m.targets;
    j["seeds"] = {{"source", m.seeds_source}, {"count", m.ids.size()}, {"ids", m.ids}};
    j["shard"] = {{"index", m.shard.index}, {"count", m.shard.count}};
    j["done"] = m.done;
    if (m.summary)
        j["summary"] = {{"seeds", m.summary->seeds},
                        {"ok", m.summary->ok},
                        {"failed", m.summary->failed},
                        {"policy_evaluations", optional_json(m.summary->policy_evaluations)}};
    return j;
}

}  // namespace

std::string manifest_text(const Manifest& m) { return manifest_json(m).dump(2) + "\n"; }

Manifest read_manifest(const std::string& path) {
    const JsonDocument doc{path, kBatchHint};
    const Json root = Field::parse(files::read(path, kBatchHint), path, kBatchHint);
    const Field r(root, "", doc);
    r.expect_schema("rrcf.batch/1", "batch manifest");
    Manifest m;
    m.tool_version = r.at("tool").at("version").string();
    m.spec = r.at("spec").string();
    m.policy_path = r.at("policy").at("path").string();
    m.policy_sha256 = r.at("policy").at("sha256").string();
    if (const auto agent = r.at("policy").optional("agent")) m.agent = agent->string();
    if (const auto backend = r.at("policy").optional("backend")) m.backend = backend->named<Backend>();
    m.mode = r.at("mode").named<Mode>();
    if (const auto cf = r.optional("cf_search")) m.cf_search = cf->named<CfSearch>();
    if (const auto targets = r.optional("targets")) {
        m.targets.emplace();
        for (const Field& t : targets->items())
            m.targets->push_back(static_cast<ActionId>(std::min<std::uint64_t>(t.count(), INT32_MAX)));
    }
    const Field seeds = r.at("seeds");
    m.seeds_source = seeds.at("source").string();
    std::set<std::string> unique;
    for (const Field& id : seeds.at("ids").items()) {
        m.ids.push_back(seed_id(id));
        if (!unique.insert(m.ids.back()).second) id.fail("seed id '" + m.ids.back() + "' appears twice");
    }
    if (seeds.at("count").count() != m.ids.size()) seeds.at("count").fail("is not the number of ids");
    const Field shard = r.at("shard");
    m.shard = {shard.at("index").count(), shard.at("count").count()};
    if (m.shard.count == 0 || m.shard.index >= m.shard.count) shard.fail("is not a shard K/N with K < N");
    m.done = r.at("done").boolean();
    if (const auto s = r.optional("summary")) {
        m.summary = Manifest::Summary{s->at("seeds").count(), s->at("ok").count(), s->at("failed").count(),
                                      s->at("policy_evaluations").count_or_null()};
    }
    return m;
}

std::optional<std::string> batch_difference(const Manifest& a, const Manifest& b, bool any_shard) {
    if (a.spec != b.spec) return "its spec differs";
    if (a.policy_path != b.policy_path || a.policy_sha256 != b.policy_sha256) return "its policy differs";
    if (a.agent != b.agent) return "its agent differs";
    // A network's batch from before runtimes were chosen ran on OpenCV DNN.
    if (a.backend.value_or(Backend::opencv) != b.backend.value_or(Backend::opencv) && (a.backend || b.backend))
        return "its network ran on " + std::string(to_string(a.backend.value_or(Backend::opencv))) +
               ", this run's on " + std::string(to_string(b.backend.value_or(Backend::opencv)));
    if (a.mode != b.mode) return "its mode differs";
    if (a.cf_search != b.cf_search) return "its cf_search differs";
    if (a.targets != b.targets) return "its targets differ";
    if (a.ids != b.ids) return "its seeds differ";
    if (a.shard.count != b.shard.count || (!any_shard && a.shard.index != b.shard.index))
        return "its shard differs: it holds shard " + std::to_string(a.shard.index) + "/" +
               std::to_string(a.shard.count) + ", this run is " + std::to_string(b.shard.index) + "/" +
               std::to_string(b.shard.count) + "; to rerun it, pass --shard " + std::to_string(a.shard.index) + "/" +
               std::to_string(a.shard.count) + " --resume";
    return std::nullopt;
}

namespace {

// StoredReport and Explanation name these fields alike; only the region's size differs.
template <class Answer>
SummaryRow row_of(const Answer& r, std::uint64_t region_size, const Spec& spec, const Seed& seed) {
    SummaryRow row;
    row.id = seed.id;
    row.position = seed.position;
    row.state = state_cells(spec, r.seed);
    row.action = spec.actions[static_cast<std::size_t>(r.seed_action)];
    row.region_size = region_size;
    row.rho = r.rho;
    row.metric_minimal = r.metric_minimal;
    row.minimal = r.minimal.size();
    row.complete = r.complete.region && r.complete.boundary && r.complete.radius && r.complete.tied_minima;
    row.visited = r.stats.visited;
    row.policy_queries = r.stats.policy_queries;
    row.elapsed_s = r.stats.elapsed_s;
    row.status = r.stopped ? std::string("stopped: ") + to_string(*r.stopped) : "ok";
    return row;
}

}  // namespace

SummaryRow row_from_report(const StoredReport& r, const Spec& spec, const Seed& seed) {
    return row_of(r, r.region_size, spec, seed);
}

SummaryRow row_from_explanation(const Explanation& ex, const Spec& spec, const Seed& seed) {
    return row_of(ex, ex.region_size(), spec, seed);
}

std::string summary_json_line(const SummaryRow& row) { return row_json(row).dump(); }

SummaryRow read_summary_line(const std::string& text, const std::string& source, int line) {
    const std::string where = source + ":" + std::to_string(line);
    const JsonDocument doc{where, "was the shard finished? rerun it with rrcf batch --resume"};
    const Json root = Field::parse(text, where, doc.hint);
    const Field r(root, "", doc);
    if (!root.is_object()) r.fail("not a summary row");
    SummaryRow row;
    row.id = seed_id(r.at("id"));
    row.position = r.at("position").count();
    row.state = r.at("state").string();
    row.action = r.at("action").string_or_null();
    row.region_size = r.at("region_size").count_or_null();
    row.rho = r.at("rho").count_or_null();
    if (const auto mm = r.optional("metric_minimal"); mm && !mm->is_null()) row.metric_minimal = mm->boolean();
    row.minimal = r.at("minimal").count_or_null();
    if (const Field c = r.at("complete"); !c.is_null()) row.complete = c.boolean();
    row.visited = r.at("visited").count_or_null();
    row.policy_queries = r.at("policy_queries").count_or_null();
    if (const Field e = r.at("elapsed_s"); !e.is_null()) row.elapsed_s = e.number();
    row.status = r.at("status").string();
    return row;
}

std::string summary_csv_header() {
    std::string h;
    for (const char* c : kColumns) h += (h.empty() ? "" : ",") + std::string(c);
    return h + "\n";
}

std::string summary_csv_line(const SummaryRow& r) {
    const Json row = row_json(r);
    std::string line;
    bool first = true;
    for (const char* c : kColumns) {
        const Json& v = row[c];
        const std::string cell = v.is_null() ? "" : v.is_string() ? v.get<std::string>() : v.dump();
        line += (first ? "" : ",") + csv::cell(cell);
        first = false;
    }
    return line;
}

SeedError seed_error(const Spec& spec, const Seed& seed, const std::string& message) {
    SeedError e;
    e.id = seed.id;
    e.position = seed.position;
    e.line = seed.line;
    if (seed.state) e.state = state_cells(spec, *seed.state);
    e.status = "error: " + message;
    return e;
}

std::string seed_error_text(const SeedError& e) {
    Json j;
    j["schema"] = "rrcf.seed-error/1";
    j["id"] = e.id;
    j["position"] = e.position;
    j["line"] = e.line;
    j["state"] = optional_json(e.state);
    j["status"] = e.status;
    return j.dump(2) + "\n";
}

SeedError read_seed_error(const std::string& text, const std::string& source) {
    const JsonDocument doc{source, kBatchHint};
    const Json root = Field::parse(text, source, kBatchHint);
    const Field r(root, "", doc);
    r.expect_schema("rrcf.seed-error/1", "seed error record");
    SeedError e;
    e.id = seed_id(r.at("id"));
    e.position = r.at("position").count();
    e.line = static_cast<int>(std::min<std::uint64_t>(r.at("line").count(), INT32_MAX));
    e.state = r.at("state").string_or_null();
    e.status = r.at("status").string();
    return e;
}

SummaryRow row_from_error(const SeedError& e) {
    SummaryRow row;
    row.id = e.id;
    row.position = e.position;
    row.state = e.state.value_or("");
    row.status = e.status;
    return row;
}

std::optional<SummaryRow> existing_row(const fs::path& dir, const Spec& spec, const Seed& seed) {
    auto read = [&](const fs::path& path, auto&& row_of) -> std::optional<SummaryRow> {
        std::error_code ec;
        if (!fs::exists(path, ec)) return std::nullopt;
        try {
            return row_of(files::read(path.string(), kBatchHint), path.string());
        } catch (const Error& e) {
            spdlog::warn("{}; the seed is explained again", e.one_line());
            return std::nullopt;
        }
    };
    if (auto row = read(dir / "reports" / (seed.id + ".json"), [&](const std::string& text, const std::string& path) {
            const StoredReport r = read_report(text, spec, path);
            return seed.state && r.seed == *seed.state ? std::optional(row_from_report(r, spec, seed)) : std::nullopt;
        }))
        return row;
    // An error record stands only for the state it was about: a seed whose line
    // was fixed or now names another state is explained again (and its record
    // removed); a seed with no state is checked again, which costs nothing.
    return read(dir / "errors" / (seed.id + ".json"), [&](const std::string& text, const std::string& path) {
        const SeedError e = read_seed_error(text, path);
        const bool same = seed.state && e.state && *e.state == state_cells(spec, *seed.state);
        return e.position == seed.position && same ? std::optional(row_from_error(e)) : std::nullopt;
    });
}

}  // namespace rrcf::batch_files
