#include "rrcf/diff.hpp"

#include <filesystem>
#include <map>
#include <set>
#include <vector>

#include "batch/batch_files.hpp"
#include "rrcf/error.hpp"

namespace rrcf {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace {

Json load(const std::string& path, const char* schema) {
    const auto j = batch_files::read_json(path);
    if (!j || !j->is_object() || j->value("schema", "") != schema)
        throw Error(path, std::string("is not a readable ") + schema + " file",
                    "give rrcf reports or batch directories");
    return *j;
}

std::string state_text(const Json& report, const Json& state) {
    std::string s = "(";
    const Json& factors = report["spec"]["factors"];
    for (std::size_t j = 0; j < state.size(); ++j) {
        const Json& v = state[j];
        s += (j ? "," : "") + factors[j]["name"].get<std::string>() + "=" +
             (v.is_string() ? v.get<std::string>() : v.dump());
    }
    return s + ")";
}

// A set of states, or of (state => action) pairs, by their text.
std::set<std::string> items(const Json& report, const Json& list, bool with_action) {
    std::set<std::string> out;
    if (list.is_null()) return out;  // not listed: compared by size below
    for (const Json& e : list) {
        const Json& state = with_action ? e["state"] : e;
        out.insert(state_text(report, state) + (with_action ? " ⇒ " + e["action_label"].get<std::string>() : ""));
    }
    return out;
}

void compare_sets(const std::string& what, const std::set<std::string>& a, const std::set<std::string>& b,
                  std::vector<std::string>& out) {
    if (a == b) return;
    std::vector<std::string> only_a, only_b;
    for (const auto& x : a)
        if (!b.count(x)) only_a.push_back(x);
    for (const auto& x : b)
        if (!a.count(x)) only_b.push_back(x);
    std::string line = what + (what.back() == 's' ? " differ: " : " differs: ") + std::to_string(a.size()) + " → " +
                       std::to_string(b.size());
    auto show = [&](const char* sign, const std::vector<std::string>& v) {
        for (std::size_t i = 0; i < v.size() && i < 3; ++i) line += std::string("; ") + sign + v[i];
        if (v.size() > 3) line += "; " + std::string(sign) + "… (" + std::to_string(v.size() - 3) + " more)";
    };
    show("-", only_a);
    show("+", only_b);
    out.push_back(line);
}

std::string scalar(const Json& v) { return v.is_null() ? "null" : v.is_string() ? v.get<std::string>() : v.dump(); }

// What differs between two reports of one seed ("" entries when equal).
std::vector<std::string> compare_reports(const Json& a, const Json& b) {
    std::vector<std::string> out;
    auto field = [&](const std::string& what, const Json& x, const Json& y) {
        if (x != y) out.push_back(what + " " + scalar(x) + " → " + scalar(y));
    };
    if (a["seed"]["state"] != b["seed"]["state"]) {
        out.push_back("seed state " + state_text(a, a["seed"]["state"]) + " → " + state_text(b, b["seed"]["state"]));
        return out;
    }
    field("mode", a["mode"], b["mode"]);
    field("action", a["seed"]["action_label"], b["seed"]["action_label"]);
    field("rho", a["counterfactuals"]["rho"], b["counterfactuals"]["rho"]);
    field("status", a["counterfactuals"]["status"], b["counterfactuals"]["status"]);
    for (const char* flag : {"region", "boundary", "radius", "tied_minima"})
        field(std::string("complete.") + flag, a["complete"][flag], b["complete"][flag]);
    field("region size", a["region"]["size"], b["region"]["size"]);
    field("boundary size", a["counterfactuals"]["boundary_size"], b["counterfactuals"]["boundary_size"]);
    compare_sets("region", items(a, a["region"]["states"], false), items(b, b["region"]["states"], false), out);
    compare_sets("minimal counterfactuals", items(a, a["counterfactuals"]["minimal"], true),
                 items(b, b["counterfactuals"]["minimal"], true), out);
    compare_sets("boundary counterfactuals", items(a, a["counterfactuals"]["boundary"], true),
                 items(b, b["counterfactuals"]["boundary"], true), out);
    // Added in later reports: absent keys read as null and compare equal.
    field("cf search", a["counterfactuals"].value("search", Json()), b["counterfactuals"].value("search", Json()));
    field("metric_minimal", a["counterfactuals"].value("metric_minimal", Json()),
          b["counterfactuals"].value("metric_minimal", Json()));
    const Json none = Json::array();
    const Json& ta = a.contains("targets") ? a["targets"] : none;
    const Json& tb = b.contains("targets") ? b["targets"] : none;
    std::map<std::string, const Json*> by_action;
    for (const Json& t : tb) by_action[t["action_label"].get<std::string>()] = &t;
    for (const Json& t : ta) {
        const std::string name = t["action_label"].get<std::string>();
        const auto it = by_action.find(name);
        if (it == by_action.end()) {
            out.push_back("target " + name + " only in the first");
            continue;
        }
        field("target " + name + " status", t["status"], (*it->second)["status"]);
        field("target " + name + " distance", t["distance"], (*it->second)["distance"]);
        compare_sets("target " + name + " states", items(a, t["states"], true), items(b, (*it->second)["states"], true),
                     out);
        by_action.erase(it);
    }
    for (const auto& [name, t] : by_action) out.push_back("target " + name + " only in the second");
    return out;
}

// id -> path of the report or error record, for one batch directory.
std::map<std::string, std::string> entries(const std::string& dir) {
    load((fs::path(dir) / "batch.json").string(), "rrcf.batch/1");
    std::map<std::string, std::string> m;
    for (const char* sub : {"reports", "errors"}) {
        std::error_code ec;
        for (const auto& e : fs::directory_iterator(fs::path(dir) / sub, ec)) {
            const std::string name = e.path().filename().string();
            if (name.size() > 5 && name[0] != '.' && name.ends_with(".json"))
                m[name.substr(0, name.size() - 5)] = e.path().string();
        }
    }
    return m;
}

std::vector<std::string> compare_entries(const std::string& pa, const std::string& pb) {
    const bool ra = pa.find("/errors/") == std::string::npos, rb = pb.find("/errors/") == std::string::npos;
    if (ra && rb) return compare_reports(load(pa, "rrcf.report/1"), load(pb, "rrcf.report/1"));
    const Json a = ra ? load(pa, "rrcf.report/1") : load(pa, "rrcf.seed-error/1");
    const Json b = rb ? load(pb, "rrcf.report/1") : load(pb, "rrcf.seed-error/1");
    auto status = [](const Json& j, bool report) {
        return report ? std::string("explained") : j["status"].get<std::string>();
    };
    if (status(a, ra) == status(b, rb)) return {};
    return {"status " + status(a, ra) + " → " + status(b, rb)};
}

}  // namespace

DiffResult diff_explanations(const std::string& a, const std::string& b) {
    for (const std::string& p : {a, b})
        if (!fs::exists(p)) throw Error(p, "no such file or directory", "give two reports or two batch directories");
    DiffResult r;
    if (fs::is_directory(a) != fs::is_directory(b))
        throw Error(b, "is not of the same kind as " + a, "compare two reports or two batch directories");
    auto note = [&](const std::string& seed, const std::vector<std::string>& lines) {
        ++r.compared;
        if (lines.empty()) return;
        ++r.differing;
        for (const std::string& l : lines) r.text += (seed.empty() ? "" : seed + ": ") + l + "\n";
    };
    if (!fs::is_directory(a)) {
        note("", compare_reports(load(a, "rrcf.report/1"), load(b, "rrcf.report/1")));
    } else {
        const auto ea = entries(a), eb = entries(b);
        std::set<std::string> ids;
        for (const auto& [id, path] : ea) ids.insert(id);
        for (const auto& [id, path] : eb) ids.insert(id);
        for (const std::string& id : ids) {
            const auto ia = ea.find(id), ib = eb.find(id);
            if (ia == ea.end())
                note("seed " + id, {"missing in " + a});
            else if (ib == eb.end())
                note("seed " + id, {"missing in " + b});
            else
                note("seed " + id, compare_entries(ia->second, ib->second));
        }
    }
    r.equal = r.differing == 0;
    r.text += r.equal
                  ? "equal: " + std::to_string(r.compared) + (r.compared == 1 ? " explanation\n" : " explanations\n")
                  : std::to_string(r.differing) + " of " + std::to_string(r.compared) + " differ\n";
    return r;
}

}  // namespace rrcf
