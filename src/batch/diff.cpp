// rrcf diff: two reports, or two batch directories seed by seed, compared by
// what a person reads of them (states and action labels), never by stats.
#include "rrcf/diff.hpp"

#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <vector>

#include "batch/batch_files.hpp"
#include "rrcf/error.hpp"
#include "rrcf/report_reader.hpp"
#include "util/files.hpp"
#include "util/utf8.hpp"

namespace rrcf {

namespace fs = std::filesystem;

namespace {

const char* const kDiffHint = "give rrcf reports or batch directories";

// A report with the spec it was made with (its own spec section).
struct Explained {
    Spec spec;
    StoredReport report;
};

Explained load_report(const std::string& path) {
    const std::string text = files::read(path, kDiffHint);
    Spec spec = spec_from_report(text, path);
    StoredReport report = read_report(text, spec, path);
    return {std::move(spec), std::move(report)};
}

const std::string& label(const Explained& e, ActionId a) { return e.spec.actions[static_cast<std::size_t>(a)]; }

// A state's values as the report writes them, without the factor names.
std::vector<std::string> values(const Explained& e, StateIndex s) {
    std::vector<std::string> v;
    for (std::size_t j = 0; j < e.spec.space.factors.size(); ++j)
        v.push_back(value_text(e.spec.space.factors[j], position(e.spec.space, s, j)));
    return v;
}

// A set of states, or of (state ⇒ action) pairs, by their text.
std::set<std::string> items(const Explained& e, const std::vector<StateIndex>* states) {
    std::set<std::string> out;
    for (StateIndex s : *states) out.insert(state_text(e.spec.space, s));
    return out;
}
std::set<std::string> items(const Explained& e, const std::vector<StoredCounterfactual>* list) {
    std::set<std::string> out;
    for (const StoredCounterfactual& c : *list)
        out.insert(state_text(e.spec.space, c.state) + " ⇒ " + label(e, c.labelled));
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

// Values as the report writes them: null, true/false, numbers, names.
std::string text(const std::optional<std::uint64_t>& v) { return v ? std::to_string(*v) : "null"; }
std::string text(const std::optional<bool>& v) { return v ? (*v ? "true" : "false") : "null"; }
std::string text(bool v) { return v ? "true" : "false"; }
std::string text(std::uint64_t v) { return std::to_string(v); }
std::string text(const std::string& v) { return v; }
template <NamedEnum E>
std::string text(E v) {
    return to_string(v);
}
template <NamedEnum E>
std::string text(const std::optional<E>& v) {
    return v ? to_string(*v) : "null";
}

class ReportComparison {
public:
    // Holds references: a and b must outlive it.
    ReportComparison(const Explained& a, const Explained& b) : a_(a), b_(b) {}

    std::vector<std::string> run() {
        const StoredReport &ra = a_.report, &rb = b_.report;
        if (values(a_, ra.seed) != values(b_, rb.seed)) {
            out_.push_back("seed state " + state_text(a_.spec.space, ra.seed) + " → " +
                           state_text(b_.spec.space, rb.seed));
            return out_;
        }
        field("mode", ra.mode, rb.mode);
        field("action", label(a_, ra.seed_labelled), label(b_, rb.seed_labelled));
        field("rho", ra.rho, rb.rho);
        field("status", ra.status, rb.status);
        field("complete.region", ra.complete.region, rb.complete.region);
        field("complete.boundary", ra.complete.boundary, rb.complete.boundary);
        field("complete.radius", ra.complete.radius, rb.complete.radius);
        field("complete.tied_minima", ra.complete.tied_minima, rb.complete.tied_minima);
        field("region size", ra.region_size, rb.region_size);
        field("boundary size", ra.boundary_size, rb.boundary_size);
        // A list one report leaves out (--region-output summary) is compared by its size alone, a
        // list cut short by its count and the states both list; either makes the comparison partial.
        if (ra.region && rb.region)
            compare_sets("region", items(a_, &*ra.region), items(b_, &*rb.region), out_);
        else
            partial_ = true;
        field("minimal count", ra.minimal_count, rb.minimal_count);
        compare_lists("minimal counterfactuals", ra.minimal, ra.minimal_count, rb.minimal, rb.minimal_count);
        if (ra.boundary && rb.boundary)
            compare_sets("boundary counterfactuals", items(a_, &*ra.boundary), items(b_, &*rb.boundary), out_);
        else
            partial_ = partial_ || ra.boundary_size || rb.boundary_size;
        // Added in later reports: absent keys read as null.
        field("cf search", ra.cf_search, rb.cf_search);
        field("metric_minimal", ra.metric_minimal, rb.metric_minimal);
        targets();
        return out_;
    }

private:
    template <class T>
    void field(const std::string& what, const T& x, const T& y) {
        if (!(x == y)) out_.push_back(what + " " + text(x) + " → " + text(y));
    }

    void targets() {
        std::map<std::string, const StoredTarget*> by_action;
        for (const StoredTarget& t : b_.report.targets) by_action[label(b_, t.labelled)] = &t;
        for (const StoredTarget& t : a_.report.targets) {
            const std::string name = label(a_, t.labelled);
            const auto it = by_action.find(name);
            if (it == by_action.end()) {
                out_.push_back("target " + name + " only in the first");
                continue;
            }
            field("target " + name + " status", t.status, it->second->status);
            field("target " + name + " distance", t.distance, it->second->distance);
            field("target " + name + " count", t.count, it->second->count);
            compare_lists("target " + name + " states", t.states, t.count, it->second->states, it->second->count);
            by_action.erase(it);
        }
        for (const auto& [name, t] : by_action) out_.push_back("target " + name + " only in the second");
    }

    // Lists of counterfactuals sorted by (distance, state), either maybe cut
    // short at its listing bound: compared as sets over the part both would
    // list (up to the first bounded list's last entry), by state: states only
    // in the first, only in the second, and listed by both with another action.
    // Every difference is named (these lists are short; regions are not).
    void compare_lists(const std::string& what, const std::vector<StoredCounterfactual>& a, std::uint64_t a_count,
                       const std::vector<StoredCounterfactual>& b, std::uint64_t b_count) {
        using Key = std::pair<Distance, StateIndex>;
        std::optional<Key> cutoff;  // past it, a bounded list may leave out what the other lists
        for (const auto* list : {&a, &b}) {
            if (list->size() >= (list == &a ? a_count : b_count)) continue;
            partial_ = true;
            if (list->empty()) return;  // nothing of it to compare
            const Key last{list->back().distance, list->back().state};
            cutoff = cutoff ? std::min(*cutoff, last) : last;
        }
        const auto by_state = [&](const Explained& e, const std::vector<StoredCounterfactual>& list) {
            std::map<std::string, std::string> m;  // state text -> action label
            for (const StoredCounterfactual& c : list)
                if (!cutoff || Key{c.distance, c.state} <= *cutoff)
                    m[state_text(e.spec.space, c.state)] = label(e, c.labelled);
            return m;
        };
        const auto in_a = by_state(a_, a), in_b = by_state(b_, b);
        if (in_a == in_b) return;
        std::string line = what + " differ: " + std::to_string(a_count) + " → " + std::to_string(b_count);
        for (const auto& [state, action] : in_a)
            if (!in_b.count(state)) line += "; -" + state + " ⇒ " + action;
        for (const auto& [state, action] : in_b)
            if (!in_a.count(state)) line += "; +" + state + " ⇒ " + action;
        for (const auto& [state, action] : in_a)
            if (const auto it = in_b.find(state); it != in_b.end() && it->second != action)
                line += "; ~" + state + " ⇒ " + action + " → " + it->second;
        if (cutoff) line += " (compared up to the shorter listing)";
        out_.push_back(line);
    }

    const Explained &a_, &b_;
    std::vector<std::string> out_;

public:
    bool partial_ = false;  // some list was compared by its size, or only in part
};

struct Entry {
    std::string path;
    bool report = true;  // else an error record
};

// id -> its report or error record, for one batch directory.
std::map<std::string, Entry> entries(const std::string& dir) {
    batch_files::read_manifest((fs::path(dir) / "batch.json").string());
    std::map<std::string, Entry> m;
    for (const char* sub : {"reports", "errors"}) {
        std::error_code ec;
        for (const auto& e : fs::directory_iterator(fs::path(dir) / sub, ec)) {
            const std::string name = e.path().filename().string();
            if (name.size() > 5 && name[0] != '.' && name.ends_with(".json"))
                m[name.substr(0, name.size() - 5)] = {e.path().string(), std::string(sub) == "reports"};
        }
    }
    return m;
}

std::string entry_status(const Entry& e) {
    if (e.report) return "explained";
    return batch_files::read_seed_error(files::read(e.path, kDiffHint), e.path).status;
}

std::vector<std::string> compare_entries(const Entry& a, const Entry& b, bool& partial) {
    if (a.report && b.report) {
        const Explained ra = load_report(a.path), rb = load_report(b.path);
        ReportComparison c(ra, rb);
        std::vector<std::string> lines = c.run();
        partial = c.partial_;
        return lines;
    }
    if (a.report) load_report(a.path);  // damaged files are refused, not compared
    if (b.report) load_report(b.path);
    const std::string sa = entry_status(a), sb = entry_status(b);
    if (sa == sb) return {};
    return {"status " + sa + " → " + sb};
}

}  // namespace

DiffResult diff_explanations(const std::string& a, const std::string& b) {
    for (const std::string& p : {a, b})
        if (!fs::exists(p)) throw Error(p, "no such file or directory", "give two reports or two batch directories");
    DiffResult r;
    if (fs::is_directory(a) != fs::is_directory(b))
        throw Error(b, "is not of the same kind as " + a, "compare two reports or two batch directories");
    auto note = [&](const std::string& seed, const std::vector<std::string>& lines, bool partial = false) {
        ++r.compared;
        r.partial += partial;
        if (lines.empty()) return;
        ++r.differing;
        for (const std::string& l : lines) r.text += (seed.empty() ? "" : seed + ": ") + l + "\n";
    };
    if (!fs::is_directory(a)) {
        const Explained ra = load_report(a), rb = load_report(b);
        ReportComparison c(ra, rb);
        const std::vector<std::string> lines = c.run();
        note("", lines, c.partial_);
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
            else {
                bool partial = false;
                const std::vector<std::string> lines = compare_entries(ia->second, ib->second, partial);
                note("seed " + id, lines, partial);
            }
        }
    }
    r.equal = r.differing == 0;
    r.text += r.equal ? "equal: " + std::to_string(r.compared) + (r.compared == 1 ? " explanation" : " explanations")
                      : std::to_string(r.differing) + " of " + std::to_string(r.compared) + " differ";
    if (r.partial)
        r.text += " (in " + std::to_string(r.partial) +
                  " a list was compared only by its size, or by the states both reports list: "
                  "--region-output list compares all)";
    r.text = utf8::printable(r.text + "\n", "\n");  // labels and paths from the reports: no terminal escapes
    return r;
}

}  // namespace rrcf
