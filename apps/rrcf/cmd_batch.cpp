// rrcf batch: every seed of a list, in parallel, resumable and shardable.
#include <spdlog/spdlog.h>

#include <iostream>
#include <thread>

#include "command.hpp"
#include "flags.hpp"
#include "progress.hpp"
#include "rrcf/batch.hpp"
#include "rrcf/seeds.hpp"

namespace rrcf::cli {

namespace {

constexpr int kExitSeedsFailed = 3;

class Batch final : public Command {
public:
    void add_flags(CLI::App& cmd) override {
        policy_.add(cmd, [this](CLI::Option* o) { return require(o); });
        require(cmd.add_option("--seeds", seeds_,
                               "seed list: CSV with factor-name header, JSON Lines, or --state lines; - for stdin; "
                               "all: every valid state"));
        require(cmd.add_option("--out", out_, "output directory")->check(kFileName));
        search_.add(cmd, /*mask=*/false);
        cmd.add_option("--jobs,-j", jobs_, "threads, each explaining one seed (default: all cores)")->check(kCount);
        cmd.add_flag("--resume", resume_, "continue a batch in --out: skip seeds already done");
        cmd.add_option("--shard", shard_, "K/N: the seeds whose position % N == K; auto: from Slurm or Kubernetes");
        cmd.add_option("--shard-count", shard_count_, "N for --shard auto with JOB_COMPLETION_INDEX")->check(kCount);
        cmd.add_flag("--quiet,-q", quiet_, "no progress, warnings only");
        cmd.add_flag("--render", render_, "also draw each explanation: DIR/reports/<id>.svg");
    }

    bool quiet() const override { return quiet_; }

    bool interruptible() const override { return true; }

    int run() override {
        const Stopwatch watch;
        const Spec spec = policy_.load_spec();
        const PolicyFile file = identify_policy_file(policy_.policy, policy_.policy_format);
        PolicyOptions popt = policy_.options();
        popt.jobs = jobs_ ? jobs_ : std::max(1u, std::thread::hardware_concurrency());  // as the seeds' threads
        const auto validity = make_state_filter(spec.space, spec.validity);
        const BatchOptions o = options(spec, popt, validity.get());
        const std::vector<Seed> seeds =
            seeds_ == "all" ? all_seeds(spec.space, validity.get()) : read_seeds(spec.space, seeds_);
        spdlog::debug("spec {}: {} states; {} seeds from {} ({:.3f} s)", spec.path, spec.space.size, seeds.size(),
                      seeds_, watch.seconds());
        ProgressLine progress(quiet_);
        if (progress.on())
            popt.progress = [&progress](std::uint64_t done, std::uint64_t total) {
                progress.states("materializing the policy", done, total);
            };
        const Stopwatch loading;
        const auto policy = with_test_signal(load_policy(spec, file, popt));
        progress.clear();
        check_bounds_engine(*policy, o.search);
        spdlog::debug("policy {} ({}) loaded in {:.3f} s", file.path, file.format, loading.seconds());
        const Stopwatch running;
        const BatchResult r = run_batch(spec, file, *policy, seeds, o);
        spdlog::debug("batch ran in {:.3f} s", running.seconds());
        if (r.interrupted) {
            std::cerr << "rrcf: error: " << out_ << ": interrupted after " << r.ok + r.failed << " of " << r.seeds
                      << " seeds (rerun with --resume to finish)\n";
            return kExitInterrupted;
        }
        spdlog::info("{} seed{}: {} ok, {} failed{}{}", r.seeds, r.seeds == 1 ? "" : "s", r.ok, r.failed,
                     r.resumed ? ", " + std::to_string(r.resumed) + " resumed" : "",
                     r.policy_evaluations ? ", " + std::to_string(*r.policy_evaluations) + " states answered by the " +
                                                (is_computed(file) && file.format != "exec" ? "network" : "program")
                                          : "");
        return r.failed ? kExitSeedsFailed : 0;
    }

private:
    BatchOptions options(const Spec& spec, const PolicyOptions& popt, const StateFilter* validity) const {
        BatchOptions o;
        o.search = search_.options(popt, spec);
        o.search.interrupt = &g_interrupted;
        o.search.validity = validity;
        o.region_output = search_.output();
        if (o.region_output == RegionOutput::mask)
            throw Error("--region-output", "mask is not available in batches (one mask of the whole space per seed)",
                        "use summary, list or auto; explain writes masks");
        if (render_ && o.region_output == RegionOutput::summary)
            throw Error("--render", "a picture needs the region, and --region-output summary lists none",
                        "use --region-output list or auto with --render");
        o.search.jobs = 1;  // seeds run in parallel; each search on one thread
        o.render = render_;
        o.out_dir = out_;
        o.seeds_source = seeds_;
        o.jobs = jobs_;
        o.resume = resume_;
        o.progress = quiet_ ? Progress::quiet : Progress::automatic;
        if (shard_ == "auto")
            o.shard = shard_from_environment(shard_count_);
        else if (!shard_.empty())
            o.shard = parse_shard(shard_);
        if (const char* die = std::getenv("RRCF_TEST_DIE_AFTER")) o.die_after = std::stoul(die);
        return o;
    }

    PolicyFlags policy_;
    SearchFlags search_;
    std::string seeds_, out_, shard_;
    std::optional<std::size_t> shard_count_;
    unsigned jobs_ = 0;
    bool resume_ = false, quiet_ = false, render_ = false;
};

}  // namespace

std::unique_ptr<Command> make_batch() { return std::make_unique<Batch>(); }

}  // namespace rrcf::cli
