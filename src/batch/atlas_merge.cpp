#include "rrcf/atlas_merge.hpp"

#include <algorithm>
#include <map>

#include "rrcf/atlas_files.hpp"
#include "rrcf/error.hpp"
#include "rrcf/state.hpp"
#include "rrcf/validity.hpp"

namespace rrcf {

namespace {

constexpr const char* kMergeHint = "give every shard of one rrcf atlas --shard run once";

// The joined actions, answered from memory: the policy the shards asked, replayed.
class JoinedActions final : public Policy {
public:
    explicit JoinedActions(std::vector<std::int16_t> actions) : actions_(std::move(actions)) {}
    void act(std::span<const StateIndex> states, std::span<ActionId> out) override {
        for (std::size_t i = 0; i < states.size(); ++i) out[i] = actions_[states[i]];
    }
    bool answers_from_memory() const override { return true; }

private:
    std::vector<std::int16_t> actions_;
};

bool same_settings(const std::vector<PolicySetting>& a, const std::vector<PolicySetting>& b) {
    return std::equal(a.begin(), a.end(), b.begin(), b.end(), [](const PolicySetting& x, const PolicySetting& y) {
        return x.key == y.key && x.value == y.value && x.source == y.source;
    });
}

// Every shard of one run, once: the first one's count, policy and settings are the others'.
void check_one_run(const std::vector<std::string>& dirs, const std::vector<AtlasShard>& shards) {
    const AtlasShard& first = shards.front();
    std::map<std::size_t, std::size_t> seen;  // shard index -> its position in dirs
    for (std::size_t i = 0; i < shards.size(); ++i) {
        const AtlasShard& s = shards[i];
        if (s.count != first.count)
            throw Error(dirs[i],
                        "is shard " + std::to_string(s.index) + " of " + std::to_string(s.count) + ", " + dirs[0] +
                            " one of " + std::to_string(first.count),
                        kMergeHint);
        if (s.policy.path != first.policy.path || s.policy.format != first.policy.format ||
            s.policy.sha256 != first.policy.sha256 || !same_settings(s.settings, first.settings))
            throw Error(dirs[i], "was made with another policy than " + dirs[0] + " (" + s.policy.path + ")",
                        kMergeHint);
        if (const auto [at, fresh] = seen.emplace(s.index, i); !fresh)
            throw Error(dirs[i], "is shard " + std::to_string(s.index) + ", as " + dirs[at->second] + " is",
                        kMergeHint);
    }
    for (std::size_t k = 0; k < first.count; ++k)
        if (!seen.count(k))
            throw Error("merge", "shard " + std::to_string(k) + " of " + std::to_string(first.count) + " is missing",
                        kMergeHint);
}

// The actions of the whole space; an action exactly where the spec allows a state.
std::vector<std::int16_t> join(const std::vector<std::string>& dirs, std::vector<AtlasShard>& shards, const Spec& spec,
                               const StateFilter* validity) {
    std::vector<std::int16_t> actions(spec.space.size);
    for (std::size_t i = 0; i < shards.size(); ++i) {
        const AtlasShard& s = shards[i];
        for (StateIndex t = s.range.first; t < s.range.end; ++t) {
            const std::int16_t a = s.actions[t - s.range.first];
            const bool valid = !validity || validity->valid(t);
            if (valid != (a >= 0))
                throw Error(dirs[i],
                            "state " + state_text(spec.space, t) +
                                (valid ? " has no action, yet the spec allows it"
                                       : " has an action, yet the spec rules it out"),
                            "merge with the spec (and constraints) the shards were made with");
            actions[t] = a;
        }
        std::vector<std::int16_t>().swap(shards[i].actions);  // held once, in `actions`
    }
    return actions;
}

}  // namespace

std::optional<AtlasShard> ask_atlas_shard(const Spec& spec, Policy& policy, const StateFilter* validity, Shard shard,
                                          std::size_t batch_size, const std::atomic<bool>* interrupt,
                                          const std::function<void(std::uint64_t, std::uint64_t)>& progress) {
    AtlasShard out;
    out.index = shard.index;
    out.count = shard.count;
    out.range = atlas_shard_range(spec.space.size, shard.index, shard.count);
    const StateIndex n = out.range.end - out.range.first;
    out.actions.assign(n, -1);
    batch_size = std::max<std::size_t>(batch_size, 1);
    std::vector<StateIndex> states;
    std::vector<ActionId> answers;
    for (StateIndex at = out.range.first; at < out.range.end;) {
        if (interrupt && interrupt->load()) return std::nullopt;
        states.clear();
        for (; at < out.range.end && states.size() < batch_size; ++at)
            if (!validity || validity->valid(at)) states.push_back(at);
        answers.resize(states.size());
        policy.act(states, answers);
        for (std::size_t i = 0; i < states.size(); ++i) {
            if (answers[i] < 0 || static_cast<std::size_t>(answers[i]) >= spec.actions.size())
                throw Error(
                    "policy",
                    "answered action " + std::to_string(answers[i]) + " for " + state_text(spec.space, states[i]),
                    "an action of the spec");
            out.actions[states[i] - out.range.first] = static_cast<std::int16_t>(answers[i]);
        }
        if (progress) progress(at - out.range.first, n);
    }
    return out;
}

Atlas merge_atlas_shards(const std::vector<std::string>& dirs, const Spec& spec, const std::string& out, bool overwrite,
                         AtlasOptions options) {
    if (dirs.empty()) throw Error("merge", "no shard directories", kMergeHint);
    check_atlas_dir(out, overwrite);
    std::vector<AtlasShard> shards;
    for (const std::string& dir : dirs) shards.push_back(read_atlas_shard_dir(dir, spec));
    check_one_run(dirs, shards);
    const PolicyFile policy_file = shards.front().policy;
    const std::vector<PolicySetting> settings = shards.front().settings;
    const auto validity = make_state_filter(spec.space, spec.validity);
    JoinedActions joined(join(dirs, shards, spec, validity.get()));
    options.validity = validity.get();
    options.batch_size = std::size_t{1} << 16;
    options.actions = spec.actions.size();
    return write_streamed_atlas_dir(
        out, {spec, policy_file, settings}, overwrite,
        [&](AtlasStream& stream) {
            options.stream = &stream;
            return compute_atlas(spec.space, joined, options);
        },
        options.interrupt);
}

}  // namespace rrcf
