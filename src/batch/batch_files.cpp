#include "batch/batch_files.hpp"

#include <fstream>
#include <sstream>

#include "rrcf/space.hpp"
#include "util/csv.hpp"

namespace rrcf::batch_files {

namespace {

const char* const kColumns[] = {"id",      "position", "state",   "action",         "region_size", "rho",
                                "minimal", "complete", "visited", "policy_queries", "elapsed_s",   "status"};

std::string state_cells(const Json& state) {
    std::string s;
    for (const Json& v : state) s += (s.empty() ? "" : ",") + (v.is_string() ? v.get<std::string>() : v.dump());
    return s;
}

}  // namespace

std::optional<Json> read_json(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return std::nullopt;
    std::ostringstream text;
    text << in.rdbuf();
    try {
        return Json::parse(text.str());
    } catch (const Json::exception&) {
        return std::nullopt;
    }
}

Json row_from_report(const Json& r, const Seed& seed) {
    const Json& c = r["complete"];
    const bool complete =
        c["region"].get<bool>() && c["boundary"].get<bool>() && c["radius"].get<bool>() && c["tied_minima"].get<bool>();
    Json row;
    row["id"] = seed.id;
    row["position"] = seed.position;
    row["state"] = state_cells(r["seed"]["state"]);
    row["action"] = r["seed"]["action_label"];
    row["region_size"] = r["region"]["size"];
    row["rho"] = r["counterfactuals"]["rho"];
    row["minimal"] = r["counterfactuals"]["minimal"].size();
    row["complete"] = complete;
    row["visited"] = r["stats"]["visited"];
    row["policy_queries"] = r["stats"]["policy_queries"];
    row["elapsed_s"] = r["stats"]["elapsed_s"];
    row["status"] = r["stopped"].is_null() ? std::string("ok") : "stopped: " + r["stopped"].get<std::string>();
    return row;
}

Json error_record(const Spec& spec, const Seed& seed, const std::string& message) {
    Json e;
    e["schema"] = "rrcf.seed-error/1";
    e["id"] = seed.id;
    e["position"] = seed.position;
    e["line"] = seed.line;
    if (seed.state) {
        std::string cells;
        for (std::size_t j = 0; j < spec.space.factors.size(); ++j)
            cells += (j ? "," : "") + value_text(spec.space.factors[j], position(spec.space, *seed.state, j));
        e["state"] = cells;
    } else {
        e["state"] = nullptr;
    }
    e["status"] = "error: " + message;
    return e;
}

Json row_from_error(const Json& e) {
    Json row;
    row["id"] = e["id"];
    row["position"] = e["position"];
    row["state"] = e["state"].is_null() ? Json("") : e["state"];
    for (const char* k :
         {"action", "region_size", "rho", "minimal", "complete", "visited", "policy_queries", "elapsed_s"})
        row[k] = nullptr;
    row["status"] = e["status"];
    return row;
}

bool row_ok(const Json& row) { return row["status"] == "ok"; }

std::string summary_csv_header() {
    std::string h;
    for (const char* c : kColumns) h += (h.empty() ? "" : ",") + std::string(c);
    return h + "\n";
}

std::string summary_csv_line(const Json& row) {
    std::string line;
    bool first = true;
    for (const char* c : kColumns) {
        const Json& v = row[c];
        const std::string cell = v.is_null() ? "" : v.is_string() ? v.get<std::string>() : v.dump();
        line += (first ? "" : ",") + csv::quote(cell);
        first = false;
    }
    return line;
}

std::optional<Json> existing_row(const std::filesystem::path& dir, const Seed& seed) {
    if (auto r = read_json((dir / "reports" / (seed.id + ".json")).string())) {
        if (r->is_object() && r->value("schema", "") == "rrcf.report/1" && seed.state && r->contains("seed") &&
            (*r)["seed"].value("index", ~StateIndex{0}) == *seed.state)
            return row_from_report(*r, seed);
    }
    if (auto e = read_json((dir / "errors" / (seed.id + ".json")).string())) {
        if (e->is_object() && e->value("schema", "") == "rrcf.seed-error/1" &&
            e->value("position", ~std::size_t{0}) == seed.position)
            return row_from_error(*e);
    }
    return std::nullopt;
}

}  // namespace rrcf::batch_files
