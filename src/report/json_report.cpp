// The JSON report, schema rrcf.report/1 (docs/reports.md), section by section,
// keys in a fixed order, states sorted.
#include "report/json_text.hpp"
#include "report/listing.hpp"
#include "rrcf/report.hpp"
#include "rrcf/version.hpp"

namespace rrcf {

using namespace report_json;

namespace {

std::string number_or_null(const std::optional<Distance>& d) { return d ? std::to_string(*d) : std::string("null"); }

class JsonReport {
public:
    explicit JsonReport(const ReportInput& in)
        : in_(in), spec_(in.spec), ex_(in.explanation), w_(in.spec), l_(listing(in)) {}

    std::string write() {
        out_ = "{\n";
        header();
        region();
        counterfactuals();
        targets();
        field("notes", l_.notes);
        stats();
        out_ += "\n}\n";
        return std::move(out_);
    }

private:
    void field(const char* key, const Json& value) {
        out_ += std::string("  \"") + key + "\": ";
        emit(out_, value, 1);
        out_ += ",\n";
    }

    // What was asked of whom, and what the answer may claim.
    void header() {
        field("schema", "rrcf.report/1");
        field("tool", {{"name", "rrcf"}, {"version", kVersion}});
        field("spec", spec_json(spec_));
        field("policy", policy_json(in_.policy, in_.policy_settings));
        field("mode", to_string(ex_.mode));
        field("limits", {{"max_distance", optional_json(in_.options.max_distance)},
                         {"max_expanded", optional_json(in_.options.max_expanded)},
                         {"max_policy_queries", optional_json(in_.options.max_policy_queries)},
                         {"max_depth", optional_json(in_.options.max_depth)}});
        field("complete", {{"region", ex_.complete.region},
                           {"boundary", ex_.complete.boundary},
                           {"radius", ex_.complete.radius},
                           {"tied_minima", ex_.complete.tied_minima}});
        field("stopped", ex_.stopped ? Json(to_string(*ex_.stopped)) : Json(nullptr));
        field("seed", {{"state", state_json(spec_.space, ex_.seed)},
                       {"index", ex_.seed},
                       {"action", ex_.seed_action},
                       {"action_label", label(spec_, ex_.seed_action)},
                       {"margin", in_.margin ? Json(in_.margin->margin) : Json(nullptr)},
                       {"tied_with", in_.margin ? tied_labels() : Json(nullptr)}});
    }

    Json tied_labels() const {
        Json list = Json::array();
        for (const ActionId a : in_.margin->tied) list.push_back(label(spec_, a));
        return list;
    }

    void region() {
        out_ += "  \"region\": {\n    \"size\": " + std::to_string(ex_.region_size()) + ",\n";
        if (ex_.boxes) {  // the bounds engine's region too large to hold as states: each box by its two corners
            const auto& boxes = ex_.boxes->boxes;
            emit_list(
                out_, "boxes", true, boxes.size(),
                [&](auto&& item) {
                    for (const Box& b : boxes)
                        item([&](std::string& o) {
                            o += "{\"lo\": ";
                            w_.state(o, state_index(spec_.space, b.lo));
                            o += ", \"hi\": ";
                            w_.state(o, state_index(spec_.space, b.hi));
                            o += "}";
                        });
                },
                false);
        }
        emit_list(
            out_, "states", l_.region, ex_.region.size(),
            [&](auto&& item) {
                ex_.region.for_each([&](StateIndex s) { item([&](std::string& o) { w_.state(o, s); }); });
            },
            true);
        out_ += "  },\n";
    }

    // The first `most` of `list`.
    auto items(const std::vector<Counterfactual>& list, std::uint64_t most) {
        return [this, &list, most](auto&& item) {
            for (std::uint64_t i = 0; i < most; ++i)
                item([&](std::string& o) { w_.counterfactual(o, ex_.seed, list[i]); });
        };
    }

    void counterfactuals() {
        out_ += "  \"counterfactuals\": {\n    \"search\": \"" + std::string(to_string(ex_.cf_search)) +
                "\",\n    \"status\": \"" + std::string(to_string(ex_.status)) +
                "\",\n    \"rho\": " + number_or_null(ex_.rho) +
                ",\n    \"metric_minimal\": " + (ex_.metric_minimal ? "true" : "false") +
                ",\n    \"nearest_invalid\": " + number_or_null(ex_.nearest_invalid) + ",\n";
        emit_list(out_, "minimal", true, l_.minimal, items(ex_.minimal, l_.minimal), false);
        out_ += "    \"minimal_count\": " + std::to_string(ex_.minimal.size()) + ",\n";
        if (l_.minimal < ex_.minimal.size())  // a list cut at its bound says so (the reader requires it)
            out_ += "    \"minimal_listed_limit\": " + std::to_string(l_.minimal) + ",\n";
        emit_list(out_, "boundary", l_.boundary, ex_.boundary.size(), items(ex_.boundary, ex_.boundary.size()), false);
        out_ += "    \"boundary_size\": " + std::to_string(ex_.boundary_size) + "\n  },\n";
    }

    void targets() {
        out_ += "  \"targets\": [";
        for (std::size_t i = 0; i < ex_.targets.size(); ++i) {
            const TargetResult& t = ex_.targets[i];
            out_ += i ? ",\n    {\n" : "\n    {\n";
            out_ += "      \"action\": " + std::to_string(t.action) +
                    ",\n      \"action_label\": " + Json(label(spec_, t.action)).dump() + ",\n      \"status\": \"" +
                    to_string(t.status) + "\",\n      \"distance\": " + number_or_null(t.distance) +
                    ",\n      \"count\": " + std::to_string(t.states.size()) + ",\n      ";
            const std::uint64_t listed = l_.targets[i];
            if (listed < t.states.size()) out_ += "\"listed_limit\": " + std::to_string(listed) + ",\n      ";
            out_ += "\"states\": ";
            if (listed == 0) {
                out_ += "[]";
            } else {
                out_ += "[\n";
                for (std::size_t k = 0; k < listed; ++k) {
                    out_ += "        ";
                    w_.counterfactual(out_, ex_.seed, t.states[k]);
                    out_ += k + 1 < listed ? ",\n" : "\n";
                }
                out_ += "      ]";
            }
            out_ += "\n    }";
        }
        out_ += ex_.targets.empty() ? "],\n" : "\n  ],\n";
    }

    void stats() {
        const Json walk =
            ex_.walk ? Json{{"opened", ex_.walk->opened},
                            {"policy_queries", ex_.walk->policy_queries},
                            {"invalid", ex_.walk->invalid},
                            {"stopped", ex_.walk->stopped ? Json(to_string(*ex_.walk->stopped)) : Json(nullptr)},
                            {"elapsed_s", ex_.walk->elapsed_s}}
                     : Json(nullptr);
        out_ += "  \"stats\": ";
        emit(out_,
             {{"visited", ex_.stats.visited},
              {"opened", ex_.stats.opened},
              {"policy_queries", ex_.stats.policy_queries},
              {"elapsed_s", ex_.stats.elapsed_s},
              {"load_s", ex_.stats.load_s},
              {"materialize_s", ex_.stats.materialize_s},
              {"walk", walk}},
             1);
    }

    const ReportInput& in_;
    const Spec& spec_;
    const Explanation& ex_;
    const StateWriter w_;
    const Listing l_;
    std::string out_;
};

}  // namespace

std::string json_report(const ReportInput& in) { return JsonReport(in).write(); }

}  // namespace rrcf
