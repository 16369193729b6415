#include "rrcf/network.hpp"
#include "rrcf/policy.hpp"
#include "rrcf/policy_options.hpp"
#include "rrcf/spec.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <mutex>
#include <sstream>
#include <variant>

#include "core/threads.hpp"
#include "policy/onnx/dense_network.hpp"
#include "policy/onnx/native_backend.hpp"
#include "policy/onnx/network_bounds.hpp"
#include "policy/onnx/onnx_model.hpp"
#include "rrcf/error.hpp"
#include "rrcf/inference.hpp"
#include "spec/observation_yaml.hpp"
#include "util/files.hpp"

namespace rrcf {

namespace {

struct Resolved {
    OnnxModelInfo info;
    Observation obs;
    OnnxTensorInfo input, output;
    std::size_t width = 0;
    std::optional<std::size_t> agent;     // Markov games: the slice [N, agent, :] of a rank-3 output
    std::size_t agents = 1;               // the output's agent axis (1 without one)
    std::vector<PolicySetting> settings;  // the effective observation, key by key with its source
    std::shared_ptr<const DenseNetwork> graph;  // the graph read as a dense network (null: it is not one)
    std::shared_ptr<const DenseNetwork> dense;  // the native evaluator's network; null: OpenCV DNN runs it
    std::string backend_note;                   // why the graph is not dense (auto fell back to OpenCV DNN)
};

// The observation's layers, lowest first, each with the name it is reported under.
struct Layer {
    SettingSource source;
    ObservationConfig config;
};

bool sets(const ObservationConfig& c, const std::string& key) {
    return key == "input"         ? c.input.has_value()
           : key == "output"      ? c.output.has_value()
           : key == "dtype"       ? c.dtype.has_value()
           : key == "encoding"    ? c.encoding.has_value()
           : key == "action_from" ? c.action_from.has_value()
           : key == "scale"       ? c.scale.has_value()
           : key == "offset"      ? c.offset.has_value()
           : key == "base"        ? c.base.has_value()
                                  : c.slots.has_value();
}

std::string numbers_text(const std::vector<double>& v) {
    std::string out = "[";
    for (double x : v) {
        std::ostringstream one;
        one << x;
        out += (out.size() > 1 ? ", " : "") + one.str();
    }
    return out + "]";
}

// Every key that shapes this observation, with the layer that set it ("default" when none did).
std::vector<PolicySetting> observation_settings(const Observation& o, const std::vector<Layer>& layers,
                                                const Resolved& r, const Space& space) {
    std::vector<std::pair<std::string, std::string>> keys = {{"input", r.input.name},
                                                             {"output", r.output.name},
                                                             {"encoding", std::string(to_string(o.encoding))},
                                                             {"action_from", std::string(to_string(o.action_from))}};
    if (o.encoding == Encoding::factors || o.encoding == Encoding::template_slots) {
        keys.emplace_back("scale", numbers_text(o.scale));
        keys.emplace_back("offset", numbers_text(o.offset));
    }
    if (o.encoding == Encoding::template_slots) {
        keys.emplace_back("base", numbers_text(o.base));
        std::string slots;  // {x: 4, dir: [0, 3]}: a factor's positions together, as the YAML gives them
        for (std::size_t j = 0; j < space.factors.size(); ++j) {
            std::vector<std::string> at;
            for (const auto& [factor, slot] : o.slots)
                if (factor == j) at.push_back(std::to_string(slot));
            if (at.empty()) continue;
            std::string list = at.front();
            for (std::size_t i = 1; i < at.size(); ++i) list += ", " + at[i];
            slots += (slots.empty() ? "" : ", ") + space.factors[j].name + ": " + (at.size() > 1 ? "[" + list + "]" : list);
        }
        keys.emplace_back("slots", "{" + slots + "}");
    }
    std::vector<PolicySetting> out;
    for (const auto& [key, value] : keys) {
        SettingSource source = SettingSource::defaulted;
        for (const Layer& l : layers)
            if (sets(l.config, key)) source = l.source;
        out.push_back({key, value, source});
    }
    return out;
}

const OnnxTensorInfo& pick(const std::vector<OnnxTensorInfo>& list, const std::string& name, const std::string& path,
                           const char* what) {
    if (name.empty()) return list.front();
    std::string names;
    for (const OnnxTensorInfo& t : list) {
        if (t.name == name) return t;
        names += (names.empty() ? "" : ", ") + t.name;
    }
    throw Error(path, std::string("the network has no ") + what + " named '" + name + "'",
                std::string(what) + "s: " + names);
}

// The output read: the one named, else for several agents the agent's own
// output (one per agent, in the spec's order) unless one joint output holds all.
const OnnxTensorInfo& pick_output(const Resolved& r, const Spec& spec, const std::string& path) {
    if (!r.obs.output.empty() || spec.agents.size() <= 1 || r.info.outputs.size() != spec.agents.size())
        return pick(r.info.outputs, r.obs.output, path, "output");
    return r.info.outputs[*r.agent];
}

// An output that declares a width other than the spec's number of actions is a
// spec or export mistake, refused at load: argmax over it would pick among
// other actions than those declared.
void check_output_width(const Resolved& r, const Spec& spec, const std::string& path) {
    const auto& out = r.output.shape;
    if (r.obs.action_from != ActionFrom::argmax || out.size() < 2 || out.back() < 0) return;
    if (static_cast<std::size_t>(out.back()) == spec.actions.size()) return;
    throw Error(path,
                "output '" + r.output.name + "' has " + std::to_string(out.back()) +
                    " values per state, the spec declares " + std::to_string(spec.actions.size()) + " actions",
                "declare one action per network output");
}

// The native evaluator where the graph is dense and the options allow it; the
// choice is a setting, so that reports say which runtime gave the answers.
void choose_backend(Resolved& r, const PolicyOptions& options, const std::string& path) {
    auto dense = read_dense_network(r.info, r.input.name, r.output.name, r.width);
    if (auto* net = std::get_if<DenseNetwork>(&dense)) {
        r.graph = std::make_shared<const DenseNetwork>(std::move(*net));
        if (options.backend != Backend::opencv) r.dense = r.graph;
    } else {
        const DenseRefusal& why = std::get<DenseRefusal>(dense);
        if (options.backend == Backend::native)
            throw Error(path, "the native evaluator cannot run this network: " + why.text(),
                        "use --backend opencv, or auto (which falls back to it)");
        r.backend_note = why.text();
    }
    r.settings.push_back({"backend", r.dense ? "native" : "opencv",
                          options.backend == Backend::automatic ? SettingSource::defaulted : SettingSource::flag});
}

Resolved resolve_network(const Spec& spec, const std::string& path, const PolicyOptions& options) {
    const std::string hint = "export the policy with torch.onnx.export";
    Resolved r;
    r.info = read_onnx_info(files::read(path, "check the path given to --policy"), path);

    std::vector<Layer> layers = {{SettingSource::spec, spec.observation}};
    const std::string sidecar = sidecar_path(path);
    if (std::filesystem::is_regular_file(sidecar)) {
        const yaml::Reader reader{sidecar};
        const YAML::Node node = yaml::parse(files::read(sidecar, ""), sidecar);
        if (!node.IsNull())
            layers.push_back({SettingSource::sidecar, read_observation(reader, node, spec.space, "the side-car")});
    }
    layers.push_back({SettingSource::flag, options.observation});
    ObservationConfig config;
    for (const Layer& l : layers) config = merge(config, l.config);
    try {
        r.obs = resolve(config, spec.space);
    } catch (const std::invalid_argument& e) {
        const bool no_encoding = !config.encoding;
        throw Error(no_encoding ? path : spec.path, e.what(),
                    no_encoding ? "declare it: 'encoding: one_hot_index' (a Gymnasium Discrete observation) or another "
                                  "encoding in " +
                                      sidecar +
                                      ", in the spec's observation:, or --encoding; see "
                                      "docs/policies.md"
                                : "set observation: in the spec, in " + sidecar + " or by flags");
    }
    r.input = pick(r.info.inputs, r.obs.input, path, "input");
    r.agent = agent_index(spec, options.agent);
    r.output = pick_output(r, spec, path);
    r.width = observation_size(r.obs, spec.space);
    r.settings = observation_settings(r.obs, layers, r, spec.space);

    if (r.input.elem_type != 1)
        throw Error(path,
                    "input '" + r.input.name + "' is " + onnx_type_name(r.input.elem_type) + ", rrcf feeds float32",
                    "export the network with a float32 observation input");
    const auto& in = r.input.shape;
    if (!in.empty() && in.back() >= 0 && static_cast<std::size_t>(in.back()) != r.width)
        throw Error(path,
                    "input '" + r.input.name + "' takes " + std::to_string(in.back()) + " values per state, the " +
                        to_string(r.obs.encoding) + " encoding gives " + std::to_string(r.width),
                    "fix observation.encoding or the spec's factors");
    if (in.size() > 2)
        throw Error(path, "input '" + r.input.name + "' has shape " + shape_text(in) + "; rrcf feeds [N, width]",
                    "fold other layouts into the exported graph");
    const auto& out = r.output.shape;
    if (out.size() == 3 && spec.agents.size() > 1) {
        if (out[1] >= 0 && static_cast<std::size_t>(out[1]) != spec.agents.size())
            throw Error(path,
                        "output '" + r.output.name + "' has shape " + shape_text(out) + ", the spec declares " +
                            std::to_string(spec.agents.size()) + " agents",
                        "a joint output is [N, agents, actions]");
        r.agents = spec.agents.size();
    } else if (out.size() > 2) {
        throw Error(path,
                    "output '" + r.output.name + "' has shape " + shape_text(out) + "; rrcf needs [N] or [N, actions]",
                    spec.agents.size() > 1 ? "or [N, agents, actions] for the agents of the spec"
                                           : "flatten the output in the exported graph");
    } else if (spec.agents.size() > 1 && !r.info.outputs.empty() && r.info.outputs.size() != spec.agents.size() &&
               r.obs.output.empty()) {
        throw Error(path,
                    "the network has " + std::to_string(r.info.outputs.size()) + " outputs of rank " +
                        std::to_string(out.size()) + " for the spec's " + std::to_string(spec.agents.size()) +
                        " agents",
                    "export one output [N, agents, actions], or one output per agent in the spec's order");
    }
    check_output_width(r, spec, path);
    choose_backend(r, options, path);
    return r;
}

// Thread-safe: each call runs on a runtime instance of its own, from a pool
// grown by copying the first, so that several threads infer at once.
class OnnxPolicy final : public Policy {
public:
    // `workers`: the calls expected at once (--jobs), each given its runtime
    // instance now, so that none is made (or planned) during the search.
    OnnxPolicy(const Spec& spec, std::string path, Resolved r, std::size_t batch, unsigned workers)
        : space_(spec.space), actions_(spec.actions.size()), path_(std::move(path)), r_(std::move(r)),
          // Keep one batch of encoded rows under 64 MiB (one-hot rows of big spaces are long).
          batch_(std::clamp<std::size_t>(
              batch, 1, std::max<std::size_t>(1, (std::size_t{16} << 20) / std::max<std::size_t>(r_.width, 1)))) {
        idle_.push_back(std::make_unique<Worker>(Worker{
            r_.dense ? open_native_backend(r_.dense, workers)
                     : open_opencv_backend(path_, r_.input.name, r_.output.name, r_.info.outputs.size() == 1, workers),
            {}}));
        first_ = idle_.back()->backend.get();
        while (idle_.size() < workers) idle_.push_back(std::make_unique<Worker>(Worker{first_->copy(), {}}));
        workers_ = idle_.size();
    }

    // Sets the network up (OpenCV plans on the first run of each batch shape) at
    // load, not in the search: for `rows` at a time, and every smaller shape too
    // when the search will ask layers of any size.
    void warm_up(std::size_t rows, bool every_shape) {
        rows = std::min(rows, batch_);
        for (const auto& w : idle_)  // at load: every worker is idle
            for (std::size_t n = every_shape ? 1 : rows;; n = std::min(2 * n, rows)) {
                w->rows.assign(n * r_.width, 0.0f);
                w->backend->run(w->rows.data(), n, r_.width);
                if (n == rows) break;
            }
    }

    std::vector<PolicySetting> settings() const override { return r_.settings; }
    bool answers_concurrently() const override { return true; }

    void act(std::span<const StateIndex> states, std::span<ActionId> actions) override {
        run(states, [&](const Tensor& t, std::size_t first, std::size_t n) {
            read_actions(t, states.subspan(first, n), actions.subspan(first, n));
        });
    }

    // The outputs argmax reads, checked as act() checks them (shape, finite, in range).
    bool scores(std::span<const StateIndex> states, std::span<float> out) override {
        if (r_.obs.action_from != ActionFrom::argmax) return false;
        std::vector<ActionId> checked;
        run(states, [&](const Tensor& t, std::size_t first, std::size_t n) {
            checked.resize(n);
            read_actions(t, states.subspan(first, n), checked);
            const Rows rows = rows_of(t);
            if (rows.width != actions_)
                throw Error(path_,
                            "output '" + r_.output.name + "' came back with " + std::to_string(rows.width) +
                                " values per state, the spec declares " + std::to_string(actions_) + " actions",
                            "declare one action per network output");
            for (std::size_t i = 0; i < n; ++i)
                std::copy_n(t.data.data() + i * rows.stride + rows.offset, actions_, out.data() + (first + i) * actions_);
        });
        return true;
    }

    // Sound for the float32 network on either runtime (network_bounds.hpp):
    // the box's inputs as intervals, the outputs' bounds, their proven argmax.
    std::optional<ActionId> box_action(const Box& box, double margin) override {
        if (box_refusal()) return std::nullopt;
        const std::vector<Interval> out = output_bounds(*r_.graph, input_bounds(box));
        const std::size_t m = out.size() / r_.agents, offset = r_.agents > 1 ? *r_.agent * m : 0;
        if (m != actions_) return std::nullopt;  // act() names the mismatch on the first state asked
        const auto best = certified_argmax({out.begin() + offset, out.begin() + offset + m}, margin);
        if (!best) return std::nullopt;
        return static_cast<ActionId>(*best);
    }

    std::optional<std::string> box_refusal() const override {
        if (!r_.graph) return "a graph that is not a dense network (" + r_.backend_note + ")";
        if (r_.obs.encoding == Encoding::one_hot_index)
            return std::string("the one_hot_index encoding (every state an input of its own: a box bounds nothing)");
        if (r_.obs.action_from != ActionFrom::argmax) return std::string("action_from: value (no scores to bound)");
        return std::nullopt;
    }

private:
    // Each input's range over the box. factors and template: every input is
    // one factor's value, monotone in its position (or a constant), so the
    // box's two corners bound it; one_hot_factors: a block's entry is 1 only
    // where the range holds its position, 0 elsewhere.
    std::vector<Interval> input_bounds(const Box& box) const {
        std::vector<Interval> in(r_.width);
        if (r_.obs.encoding == Encoding::one_hot_factors) {
            std::size_t at = 0;
            for (std::size_t j = 0; j < box.lo.size(); ++j)
                for (std::uint64_t k = 0; k < space_.factors[j].size; ++k, ++at)
                    in[at] = {box.lo[j] == k && box.hi[j] == k ? 1.0 : 0.0, box.lo[j] <= k && k <= box.hi[j] ? 1.0 : 0.0};
            return in;
        }
        std::vector<float> lo(r_.width), hi(r_.width);
        encode(r_.obs, space_, state_index(space_, box.lo), lo.data());
        encode(r_.obs, space_, state_index(space_, box.hi), hi.data());
        for (std::size_t i = 0; i < r_.width; ++i)
            in[i] = {std::min<double>(lo[i], hi[i]), std::max<double>(lo[i], hi[i])};
        return in;
    }

    // Runs the network on `states`, a batch at a time: f(output, first, n).
    template <class F>
    void run(std::span<const StateIndex> states, F&& f) {
        Lease w(*this);
        for (std::size_t first = 0; first < states.size(); first += batch_) {
            const std::size_t n = std::min(batch_, states.size() - first);
            w->rows.resize(n * r_.width);
            for (std::size_t i = 0; i < n; ++i)
                encode(r_.obs, space_, states[first + i], w->rows.data() + i * r_.width);
            f(w->backend->run(w->rows.data(), n, r_.width), first, n);
        }
    }

    // Where state i's outputs are in the tensor: row i * stride + offset (the agent's block of a joint output).
    struct Rows {
        std::size_t width = 1, stride = 1, offset = 0;
    };
    Rows rows_of(const Tensor& t) const {
        const std::size_t m = t.shape.size() >= 2 ? static_cast<std::size_t>(t.shape.back()) : 1;
        const bool joint = r_.agents > 1;
        return {m, joint ? r_.agents * m : m, joint ? *r_.agent * m : 0};
    }

    void read_actions(const Tensor& t, std::span<const StateIndex> states, std::span<ActionId> actions) const {
        const std::size_t n = states.size();
        const bool joint = r_.agents > 1;
        const bool shape_ok = (joint ? t.shape.size() == 3 && static_cast<std::size_t>(t.shape[1]) == r_.agents
                                     : t.shape.size() == 1 || t.shape.size() == 2) &&
                              static_cast<std::size_t>(t.shape[0]) == n;
        if (!shape_ok) {
            std::string got;
            for (int d : t.shape) got += (got.empty() ? "" : ",") + std::to_string(d);
            throw Error(path_,
                        "output '" + r_.output.name + "' came back with shape [" + got + "] for " + std::to_string(n) +
                            " states; rrcf needs " + (joint ? "[N, agents, actions]" : "[N] or [N, actions]"),
                        "flatten the output in the exported graph");
        }
        const Rows rows = rows_of(t);
        const std::size_t m = rows.width, row_stride = rows.stride, row_offset = rows.offset;
        if (r_.obs.action_from == ActionFrom::value && m != 1)
            throw Error(path_,
                        "action_from: value needs an output of shape [N] or [N,1], got width " + std::to_string(m),
                        "use action_from: argmax for Q-values or logits");
        for (std::size_t i = 0; i < n; ++i) {
            const float* row = t.data.data() + i * row_stride + row_offset;
            for (std::size_t a = 0; a < m; ++a)
                if (!std::isfinite(row[a]))
                    throw Error(path_,
                                "the network output for state " + state_text(space_, states[i]) + " is " +
                                    (std::isnan(row[a]) ? "NaN" : "infinite"),
                                "check the model and the observation encoding");
            std::int64_t action = 0;
            if (r_.obs.action_from == ActionFrom::argmax) {
                for (std::size_t a = 1; a < m; ++a)
                    if (row[a] > row[action]) action = static_cast<std::int64_t>(a);  // ties: lowest index
            } else {
                action = static_cast<std::int64_t>(std::llround(row[0]));
                if (static_cast<double>(action) != static_cast<double>(row[0]))
                    throw Error(path_,
                                "the network output for state " + state_text(space_, states[i]) + " is " +
                                    std::to_string(row[0]) + ", not an action index",
                                "action_from: value expects integer outputs");
            }
            if (action < 0 || static_cast<std::size_t>(action) >= actions_)
                throw Error(path_,
                            "the network chose action " + std::to_string(action) + " for state " +
                                state_text(space_, states[i]) + ", outside the " + std::to_string(actions_) +
                                " declared actions",
                            "declare every action of the network in the spec");
            actions[i] = static_cast<ActionId>(action);
        }
    }

    const Space& space_;
    std::size_t actions_;
    std::string path_;
    Resolved r_;
    std::size_t batch_;

    // One runtime instance and its input rows, used by one call at a time.
    struct Worker {
        std::unique_ptr<InferenceBackend> backend;
        std::vector<float> rows;
    };
    struct Lease {
        explicit Lease(OnnxPolicy& p) : policy(p), worker(p.take_worker()) {}
        ~Lease() { policy.give_back(std::move(worker)); }
        Worker* operator->() const { return worker.get(); }
        OnnxPolicy& policy;
        std::unique_ptr<Worker> worker;
    };
    std::unique_ptr<Worker> take_worker() {
        std::lock_guard<std::mutex> lock(pool_mutex_);
        if (idle_.empty()) {            // more calls at once than --jobs said: one more instance
            idle_.reserve(++workers_);  // so that give_back never allocates
            return std::make_unique<Worker>(Worker{first_->copy(), {}});
        }
        auto w = std::move(idle_.back());
        idle_.pop_back();
        return w;
    }
    void give_back(std::unique_ptr<Worker> w) {
        std::lock_guard<std::mutex> lock(pool_mutex_);
        idle_.push_back(std::move(w));
    }

    std::mutex pool_mutex_;
    std::vector<std::unique_ptr<Worker>> idle_;
    const InferenceBackend* first_ = nullptr;  // copied for each further worker
    std::size_t workers_ = 0;                  // made so far
};

}  // namespace

std::unique_ptr<Policy> load_onnx_policy(const Spec& spec, const std::string& path, const PolicyOptions& options) {
    Resolved r = resolve_network(spec, path, options);
    auto policy = std::make_unique<OnnxPolicy>(spec, path, std::move(r), options.batch_size,
                                               static_cast<unsigned>(arena_threads(options.jobs)));
    if (materializes(spec.space.size, options))
        policy->warm_up(static_cast<std::size_t>(std::min<StateIndex>(spec.space.size, options.batch_size)), false);
    else
        policy->warm_up(options.batch_size, true);
    return policy;
}

NetworkSummary describe_onnx(const Spec& spec, const std::string& path, const PolicyOptions& options) {
    const Resolved r = resolve_network(spec, path, options);
    NetworkSummary s;
    s.observation = r.obs;
    s.encoding_size = r.width;
    s.input = r.input.name;
    s.output = r.output.name;
    s.input_shape = shape_text(r.input.shape);
    s.output_shape = shape_text(r.output.shape);
    s.input_type = onnx_type_name(r.input.elem_type);
    s.output_type = onnx_type_name(r.output.elem_type);
    if (r.output.shape.size() == 2 && r.output.shape[1] >= 0) s.output_width = r.output.shape[1];
    s.backend = r.dense ? "native" : "opencv";
    s.backend_note = r.backend_note;
    return s;
}

}  // namespace rrcf
