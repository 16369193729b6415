// rrcf atlas: every valid state's action, region and rho in one pass (docs/atlas.md).
#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>
#include <iostream>

#include "command.hpp"
#include "flags.hpp"
#include "progress.hpp"
#include "rrcf/atlas.hpp"
#include "rrcf/atlas_files.hpp"
#include "rrcf/atlas_merge.hpp"
#include "rrcf/render.hpp"
#include "rrcf/state.hpp"
#include "rrcf/validity.hpp"

namespace rrcf::cli {

namespace {

class AtlasCommand final : public Command {
public:
    void add_flags(CLI::App& cmd) override {
        policy_.add(cmd, [this](CLI::Option* o) { return require(o); });
        require(
            cmd.add_option("--out", out_, "output directory: action/region/rho/nearest.npy, regions.csv, atlas.json")
                ->check(kFileName));
        cmd.add_flag("--overwrite", overwrite_, "replace an existing --out directory (and --render file)");
        cmd.add_option("--render", render_, "also draw the atlas: FILE.svg, .html or .png")->check(kFileName);
        cmd.add_option("--colour", colour_, name_bars<AtlasView>() + " (default rho): what the cells of --render show");
        cmd.add_option("--at", at_,
                       "the slice --render draws: a state whose held factors' values it takes (default: "
                       "the first state)");
        cmd.add_option("--jobs,-j", jobs_, "threads of the distance transform (default 1)")->check(kCount);
        cmd.add_option("--shard", shard_,
                       "K/N: ask the policy for the states of index range K of N only, into a shard directory for "
                       "rrcf merge; auto: from Slurm or Kubernetes");
        cmd.add_option("--shard-count", shard_count_, "N for --shard auto (the task ID is the shard)")->check(kCount);
        cmd.add_flag("--margins", margins_,
                     "also margin.npy: each state's decision margin (a network's chosen output minus the best other)");
        cmd.add_flag("--quiet,-q", quiet_, "no progress line, warnings only");
    }

    bool quiet() const override { return quiet_; }
    bool interruptible() const override { return true; }

    int run() override {
        if (!shard_.empty()) return run_shard();
        const Stopwatch watch;
        const Spec spec = policy_.load_spec();
        const PolicyFile file = identify_policy_file(policy_.policy, policy_.policy_format);
        PolicyOptions popt = policy_.options();
        popt.materialize = Materialize::never;  // the atlas asks every state once itself
        popt.interrupt = &g_interrupted;
        check_atlas_dir(out_, overwrite_);
        const AtlasView view = parse_named<AtlasView>(colour_, "--colour");
        StateIndex at = 0;
        if (!at_.empty()) at = parse_state(spec.space, at_, "--at");
        if ((!at_.empty() || colour_ != "rho") && render_.empty())
            throw Error(at_.empty() ? "--colour" : "--at", "only says what --render draws", "add --render FILE");
        if (!at_.empty())
            if (auto why = invalid_reason(spec.space, spec.validity, at))
                throw Error("--at", "the state " + *why, "give a valid state of the slice to draw");
        if (!render_.empty()) {
            picture_format_of(render_, "--render");
            check_picture_size(spec);
            check_outside(render_, out_);
            check_output_path(render_, overwrite_);
        }
        AtlasOptions o;
        o.jobs = jobs_ ? jobs_ : 1;
        // Streamed to the files unless a picture needs the arrays kept.
        const bool streamed = render_.empty();
        if (streamed) {
            o.slab_bytes = kSlabBytes;
            o.actions = spec.actions.size();
        }
        check_atlas_memory(spec,
                           streamed ? streamed_atlas_memory_bytes(spec.space, spec.actions.size(), o.slab_bytes, o.jobs)
                                    : atlas_memory_bytes(spec.space, spec.actions.size()),
                           1, "--spec", "explain seeds with rrcf explain or rrcf batch instead");
        const auto validity = make_state_filter(spec.space, spec.validity);
        const auto policy = with_test_signal(load_policy(spec, file, popt));
        const AtlasMargins margins = margins_ ? atlas_margins(*policy, spec, popt.batch_size) : AtlasMargins();
        ProgressLine progress(quiet_);
        o.validity = validity.get();
        o.batch_size = atlas_batch_size(file, popt);
        o.interrupt = &g_interrupted;
        if (progress.on())
            o.progress = [&progress](const char* phase, std::uint64_t done, std::uint64_t total, const char* unit) {
                progress.states(phase, done, total, "", unit);
            };
        const auto compute = [&](AtlasStream* stream) {
            o.stream = stream;
            try {
                return compute_atlas(spec.space, *policy, o);
            } catch (const std::invalid_argument& e) {
                throw Error(spec.path, e.what(), "an atlas needs a smaller space");
            }
        };
        Atlas atlas;
        if (streamed) {
            atlas = write_streamed_atlas_dir(
                out_, {spec, file, policy->settings(), margins}, overwrite_,
                [&](AtlasStream& stream) {
                    Atlas computed = compute(&stream);
                    progress.phase("writing " + out_);  // the region labels, rho, regions.csv, atlas.json
                    return computed;
                },
                &g_interrupted);
            progress.clear();
            if (atlas.interrupted) return interrupted();
        } else {
            atlas = compute(nullptr);
            progress.clear();
            if (atlas.interrupted || g_interrupted.load()) return interrupted();
            progress.phase("writing " + out_);
            PendingOutput picture(
                render_, overwrite_,
                render_atlas(picture_format_of(render_, "--render"), spec, atlas, view, at, file.path));
            if (!write_atlas_dir(out_, {spec, file, policy->settings(), atlas, margins}, overwrite_, &g_interrupted))
                return interrupted();
            picture.commit();
        }
        spdlog::debug(
            "atlas of {} valid states, {} regions: asking the policy {:.6f} s, distance transform {:.6f} s, "
            "labelling {:.6f} s",
            atlas.valid_states, atlas.regions.size(), atlas.ask_s, atlas.transform_s, atlas.label_s);
        spdlog::info("{}: {} valid states, {} regions ({:.2f} s)", out_, atlas.valid_states, atlas.regions.size(),
                     watch.seconds());
        return 0;
    }

private:
    // --shard: the range's actions only, into a shard directory (rrcf merge finishes the atlas).
    int run_shard() {
        for (const auto& [set, flag] : {std::pair{!render_.empty(), "--render"},
                                        {margins_, "--margins"},
                                        {!at_.empty(), "--at"},
                                        {colour_ != "rho", "--colour"}})
            if (set)
                throw Error(flag, "is not for a shard, which holds only its states' actions",
                            "give it to the whole atlas, or draw the merged one with rrcf render");
        const Shard shard = shard_ == "auto" ? shard_from_environment(shard_count_) : parse_shard(shard_);
        const Spec spec = policy_.load_spec();
        const PolicyFile file = identify_policy_file(policy_.policy, policy_.policy_format);
        PolicyOptions popt = policy_.options();
        popt.materialize = Materialize::never;
        popt.interrupt = &g_interrupted;
        check_atlas_dir(out_, overwrite_);
        const auto validity = make_state_filter(spec.space, spec.validity);
        const auto policy = with_test_signal(load_policy(spec, file, popt));
        ProgressLine progress(quiet_);
        const std::size_t batch = atlas_batch_size(file, popt);
        std::optional<AtlasShard> part = ask_atlas_shard(
            spec, *policy, validity.get(), shard, batch, &g_interrupted, [&](std::uint64_t done, std::uint64_t total) {
                if (progress.on()) progress.states("asking the policy", done, total, "", "states");
            });
        progress.clear();
        if (!part || g_interrupted.load()) return interrupted();
        part->policy = file;
        part->settings = policy->settings();
        write_atlas_shard_dir(out_, spec, *part, overwrite_);
        spdlog::info("{}: shard {} of {}, states [{}, {})", out_, shard.index, shard.count, part->range.first,
                     part->range.end);
        return 0;
    }

    // The transform's cells a thread holds at once while the atlas streams to
    // its files (docs/atlas.md, "Memory"): above it, slab by slab.
    static constexpr std::uint64_t kSlabBytes = std::uint64_t{32} << 20;

    static int interrupted() {
        std::cerr << "rrcf: error: atlas: interrupted; nothing written\n";
        return kExitInterrupted;
    }

    // DIR is replaced whole: a picture inside it would go with the old one.
    static void check_outside(const std::string& file, const std::string& dir) {
        std::error_code ec;
        const auto f = std::filesystem::weakly_canonical(std::filesystem::absolute(file, ec), ec);
        const auto d = std::filesystem::weakly_canonical(std::filesystem::absolute(dir, ec), ec);
        const auto [end, at] = std::mismatch(d.begin(), d.end(), f.begin(), f.end());
        if (end == d.end())
            throw Error("--render", "'" + file + "' is inside --out " + dir + ", which is written whole",
                        "put the picture beside the directory");
    }

    PolicyFlags policy_;
    std::string out_, render_, colour_ = "rho", at_, shard_;
    std::optional<std::size_t> shard_count_;
    unsigned jobs_ = 1;
    bool overwrite_ = false, quiet_ = false, margins_ = false;
};

}  // namespace

std::unique_ptr<Command> make_atlas() { return std::make_unique<AtlasCommand>(); }

}  // namespace rrcf::cli
