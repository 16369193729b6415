#pragma once
// Writing the JSON of reports (private to src/report/): values, states and
// counterfactuals as rrcf.report/1 spells them, and the pretty-printer that
// keeps each state and each counterfactual on one line (so diffs stay small).
#include <nlohmann/json.hpp>

#include <charconv>
#include <string>
#include <vector>

#include "report/json_field.hpp"
#include "rrcf/policy.hpp"
#include "rrcf/policy_file.hpp"
#include "rrcf/search.hpp"
#include "rrcf/spec.hpp"

namespace rrcf::report_json {

inline std::string label(const Spec& spec, ActionId a) { return spec.actions.at(static_cast<std::size_t>(a)); }

// Fast JSON text of states and counterfactuals: reports of large regions hold
// millions of them, so they are written directly rather than through a DOM.
class StateWriter {
public:
    explicit StateWriter(const Spec& spec) : spec_(spec) {
        for (const Factor& f : spec.space.factors) {
            std::vector<std::string> quoted;
            for (const std::string& l : f.labels) quoted.push_back(Json(l).dump());
            labels_.push_back(std::move(quoted));
            names_.push_back(Json(f.name).dump());
        }
        for (const std::string& a : spec.actions) actions_.push_back(Json(a).dump());
    }
    void value(std::string& out, std::size_t j, std::uint64_t p) const {
        const Factor& f = spec_.space.factors[j];
        if (!labels_[j].empty())
            out += labels_[j][p];
        else
            number(out,
                   f.kind == FactorKind::numeric ? f.lo + static_cast<std::int64_t>(p) : static_cast<std::int64_t>(p));
    }
    void state(std::string& out, StateIndex s) const {
        out += '[';
        for (std::size_t j = 0; j < spec_.space.factors.size(); ++j) {
            if (j) out += ',';
            value(out, j, position(spec_.space, s, j));
        }
        out += ']';
    }
    void counterfactual(std::string& out, StateIndex seed, const Counterfactual& c) const {
        out += "{\"state\": ";
        state(out, c.state);
        out += ", \"index\": ";
        number(out, static_cast<std::int64_t>(c.state));
        out += ", \"action\": ";
        number(out, c.action);
        out += ", \"action_label\": ";
        out += actions_[static_cast<std::size_t>(c.action)];
        out += ", \"distance\": ";
        number(out, static_cast<std::int64_t>(c.distance));
        out += ", \"changes\": [";
        bool first = true;
        for (std::size_t j = 0; j < spec_.space.factors.size(); ++j) {
            const std::uint64_t from = position(spec_.space, seed, j), to = position(spec_.space, c.state, j);
            if (from == to) continue;
            out += first ? "{\"factor\": " : ",{\"factor\": ";
            first = false;
            out += names_[j];
            out += ", \"from\": ";
            value(out, j, from);
            out += ", \"to\": ";
            value(out, j, to);
            out += '}';
        }
        out += "]}";
    }
    static void number(std::string& out, std::int64_t v) {
        char buf[24];
        const auto r = std::to_chars(buf, buf + sizeof buf, v);
        out.append(buf, r.ptr);
    }

private:
    const Spec& spec_;
    std::vector<std::vector<std::string>> labels_;
    std::vector<std::string> names_, actions_;
};

Json value_json(const Factor& f, std::uint64_t p);
Json state_json(const Space& space, StateIndex s);
Json spec_json(const Spec& spec);
// The policy block of a report, an atlas and an atlas shard: path, format, sha256, and its settings when it has any.
Json policy_json(const PolicyFile& file, const std::vector<PolicySetting>& settings);
std::string compact(const Json& j);
// Pretty-printing for diffs: arrays of scalars and objects inside arrays stay on
// one line, so each state and each counterfactual is one line.
void emit(std::string& out, const Json& j, int indent);

// A list of one-line items under `key` at object depth 2, or null.
template <class Each>
void emit_list(std::string& out, const char* key, bool listed, std::size_t count, Each&& each, bool last) {
    out += std::string("    \"") + key + "\": ";
    if (!listed)
        out += "null";
    else if (count == 0)
        out += "[]";
    else {
        out += "[\n";
        std::size_t i = 0;
        each([&](auto&& write_item) {
            out += "      ";
            write_item(out);
            out += ++i < count ? ",\n" : "\n";
        });
        out += "    ]";
    }
    out += last ? "\n" : ",\n";
}

}  // namespace rrcf::report_json
