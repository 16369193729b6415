// rrcf merge: shard directories joined into one batch directory, or atlas
// shards (rrcf atlas --shard) into one atlas.
#include <spdlog/spdlog.h>

#include "command.hpp"
#include "flags.hpp"
#include "progress.hpp"
#include "rrcf/atlas_merge.hpp"
#include "rrcf/batch.hpp"

namespace rrcf::cli {

namespace {

class Merge final : public Command {
public:
    void add_flags(CLI::App& cmd) override {
        require(cmd.add_option("dirs", dirs_, "shard output directories (of rrcf batch, or of rrcf atlas --shard)"));
        require(cmd.add_option("--out", out_, "merged batch directory, or atlas directory"));
        cmd.add_option("--spec", spec_, "atlas shards: the spec they were made with");
        cmd.add_flag("--overwrite", overwrite_, "atlas shards: replace an existing --out atlas");
        cmd.add_option("--jobs,-j", jobs_, "atlas shards: threads of the distance transform (default 1)")
            ->check(kCount);
        cmd.add_flag("--quiet,-q", quiet_, "no progress line, warnings only");
    }

    bool quiet() const override { return quiet_; }
    bool interruptible() const override { return true; }

    int run() override {
        if (!is_atlas_shard_dir(dirs_.front())) {
            for (const auto& [set, flag] :
                 {std::pair{!spec_.empty(), "--spec"}, {overwrite_, "--overwrite"}, {jobs_ != 0, "--jobs"}})
                if (set)
                    throw Error(flag, "is for atlas shards; " + dirs_.front() + " is not one",
                                "drop " + std::string(flag));
            merge_batches(dirs_, out_);
            return 0;
        }
        if (spec_.empty())
            throw Error("--spec", "atlas shards are merged against their spec",
                        "give --spec, the spec of rrcf atlas --shard");
        const Spec spec = load_spec(spec_);
        AtlasOptions o;
        o.jobs = jobs_ ? jobs_ : 1;
        o.slab_bytes = std::uint64_t{32} << 20;  // as rrcf atlas --out streams
        o.interrupt = &g_interrupted;
        check_atlas_memory(spec,
                           streamed_atlas_memory_bytes(spec.space, spec.actions.size(), o.slab_bytes, o.jobs) +
                               2 * spec.space.size,  // the joined actions
                           1, "--spec", "merge on a machine with more memory");
        ProgressLine progress(quiet_);
        if (progress.on())
            o.progress = [&progress](const char* phase, std::uint64_t done, std::uint64_t total, const char* unit) {
                progress.states(phase, done, total, "", unit);
            };
        const Atlas atlas = merge_atlas_shards(dirs_, spec, out_, overwrite_, o);
        progress.clear();
        if (atlas.interrupted) {
            std::cerr << "rrcf: error: merge: interrupted; nothing written\n";
            return kExitInterrupted;
        }
        spdlog::info("{}: {} shards merged, {} valid states, {} regions", out_, dirs_.size(), atlas.valid_states,
                     atlas.regions.size());
        return 0;
    }

private:
    std::vector<std::string> dirs_;
    std::string out_, spec_;
    unsigned jobs_ = 0;
    bool overwrite_ = false, quiet_ = false;
};

}  // namespace

std::unique_ptr<Command> make_merge() { return std::make_unique<Merge>(); }

}  // namespace rrcf::cli
