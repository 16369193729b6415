// rrcf explain: one decision's robustness region and minimal counterfactuals.
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <iostream>

#include "command.hpp"
#include "flags.hpp"
#include "progress.hpp"
#include "rrcf/checkpoint.hpp"
#include "rrcf/output.hpp"
#include "rrcf/render.hpp"
#include "rrcf/report.hpp"
#include "rrcf/state.hpp"

namespace rrcf::cli {

namespace {

struct Interrupted {};

class Explain final : public Command {
public:
    void add_flags(CLI::App& cmd) override {
        policy_.add(cmd, [this](CLI::Option* o) { return require(o); });
        require(cmd.add_option("--state", state_, "seed state: 0,1,2,1 or x=0,y=1,P=Y,D=G"));
        search_.add(cmd, /*mask=*/true);
        cmd.add_option(
            "--format", format_,
            name_bars<ReportFormat>() + " (default: text on a terminal, else json; or from --output's extension)");
        cmd.add_option("--output,-o", output_, "write the report to FILE (atomically)")->check(kFileName);
        cmd.add_flag("--overwrite", overwrite_, "replace an existing --output file");
        cmd.add_option("--jobs,-j", search_.jobs,
                       "threads of the search, and network batches asked at once while materializing (default 1)")
            ->check(kCount);
        cmd.add_option("--render", render_, "also draw the explanation: out.svg, out.html or out.png")
            ->check(kFileName);
        cmd.add_flag("--arrows", arrows_, "--render: an arrow for each state's action where the picture shows it");
        cmd.add_option("--checkpoint", checkpoint_,
                       "on a budget, time, memory or interrupt stop, save the search to FILE for --resume-from")
            ->check(kFileName);
        cmd.add_option("--resume-from", resume_from_,
                       "go on from a checkpoint written by --checkpoint (same spec, policy, state, mode, bounds)");
        cmd.add_flag("--partial-on-interrupt", partial_on_interrupt_,
                     "on SIGINT/SIGTERM write the report reached so far (stopped: interrupted)");
        cmd.add_flag("--quiet,-q", quiet_, "no progress line, warnings only");
    }

    bool quiet() const override { return quiet_; }

    bool interruptible() const override { return true; }

    int run() override {
        prepare();
        Explanation ex = search();
        if (!checkpoint_.empty()) save_checkpoint(ex);
        const bool interrupted =
            ex.stopped == StopReason::interrupted || (ex.walk && ex.walk->stopped == StopReason::interrupted);
        if (interrupted && !partial_on_interrupt_) {
            std::cerr << "rrcf: error: explain: interrupted; nothing written (--partial-on-interrupt writes what was "
                         "reached)\n";
            return kExitInterrupted;
        }
        try {
            write_outputs(ex);
        } catch (const Interrupted&) {
            std::cerr << "rrcf: error: explain: interrupted while writing; nothing written\n";
            return kExitInterrupted;
        }
        return 0;
    }

private:
    // Reads and checks every input, and every output path, before the search.
    void prepare() {
        const Stopwatch watch;
        spec_ = policy_.load_spec();
        spdlog::debug("spec {}: {} factors, {} states, {} actions ({:.3f} s)", spec_.path, spec_.space.factors.size(),
                      spec_.space.size, spec_.actions.size(), watch.seconds());
        file_ = identify_policy_file(policy_.policy, policy_.policy_format);
        popt_ = policy_.options();
        popt_.jobs = search_.jobs;  // materializing a network asks that many batches at once
        seed_ = parse_state(spec_.space, state_, "--state");
        if (auto why = invalid_reason(spec_.space, spec_.validity, seed_))
            throw Error("--state", "the seed state " + *why, "give a valid state");
        validity_ = make_state_filter(spec_.space, spec_.validity);
        options_ = search_.options(popt_, spec_);
        options_.interrupt = &g_interrupted;
        options_.validity = validity_.get();
        progress_.emplace(quiet_);
        if (progress_->on()) {
            popt_.progress = [this](std::uint64_t done, std::uint64_t total) {
                progress_->states("materializing the policy", done, total);
            };
            options_.progress = [this](const SearchProgress& p) {  // the space bounds what a search opens
                progress_->states("searching", p.opened, spec_.space.size,
                                  p.by_distance ? "distance " + std::to_string(p.distance) : "filling the region",
                                  "states", true);
            };
        }
        format_kind_ = report_format();
        region_output_ = search_.output();
        if (region_output_ == RegionOutput::mask) {
            if (output_.empty() || output_ == "-")
                throw Error("--region-output", "mask needs --output FILE", "the mask is written next to the report");
            mask_ = std::filesystem::path(output_).replace_extension(".region.npy").string();
        }
        if (!render_.empty()) {
            picture_format_of(render_, "--render");
            check_picture_size(spec_);
            if (arrows_) check_arrows(spec_, "--arrows");
        } else if (arrows_) {
            throw Error("--arrows", "draws on a picture", "give --render out.svg, or drop --arrows");
        }
        // Every output is checked before the search, not found unusable after it.
        std::vector<std::pair<std::string, std::string>> outputs;
        if (!output_.empty() && output_ != "-") outputs.emplace_back("--output", output_);
        if (!mask_.empty()) {
            outputs.emplace_back("--region-output mask", mask_);
            outputs.emplace_back("--region-output mask", minimal_path(mask_));
        }
        if (!render_.empty()) outputs.emplace_back("--render", render_);
        if (!checkpoint_.empty()) outputs.emplace_back("--checkpoint", checkpoint_);
        check_distinct_outputs(outputs);
        for (const std::string& path : {output_ == "-" ? std::string() : output_, render_, mask_,
                                        mask_.empty() ? std::string() : minimal_path(mask_), checkpoint_})
            if (!path.empty()) check_output_path(path, overwrite_);
        key_ = checkpoint_key(spec_, file_, popt_, seed_, options_);
        options_.keep_continuation = !checkpoint_.empty();
        check_engine(spec_.space, options_);
        if (!resume_from_.empty()) from_ = read_checkpoint(resume_from_, key_);
    }

    // --format, else --output's extension (none: JSON), else text on a terminal.
    ReportFormat report_format() const {
        static constexpr std::pair<const char*, ReportFormat> kExtensions[] = {
            {".json", ReportFormat::json}, {".csv", ReportFormat::csv}, {".txt", ReportFormat::text}};
        if (const auto f = output_format<ReportFormat>(format_, output_, kExtensions, "a report's")) return *f;
        if (!output_.empty() && output_ != "-") return ReportFormat::json;
        return ::isatty(STDOUT_FILENO) ? ReportFormat::text : ReportFormat::json;
    }

    Explanation search() {
        const auto load_started = std::chrono::steady_clock::now();
        policy_object_ = with_test_signal(load_policy(spec_, file_, popt_));
        const double load_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - load_started).count();
        check_bounds_engine(*policy_object_, options_);
        Explanation ex;
        if (from_) {
            try {
                ex = resume(spec_.space, *policy_object_, *from_, options_);
            } catch (const std::invalid_argument& e) {
                throw Error(resume_from_, std::string("checkpoint does not fit this search: ") + e.what(),
                            "write it again with rrcf explain --checkpoint");
            }
            from_.reset();
        } else {
            ex = explain(spec_.space, *policy_object_, seed_, options_);
        }
        ex.stats.load_s = load_s;
        ex.stats.materialize_s = policy_object_->counters().materialize_s;
        progress_->clear();
        spdlog::debug("policy {} ({}) loaded in {:.3f} s, of which materializing {:.3f} s", file_.path, file_.format,
                      load_s, ex.stats.materialize_s);
        spdlog::debug("search: {} opened, {} visited, {} policy queries, region {}, in {:.3f} s", ex.stats.opened,
                      ex.stats.visited, ex.stats.policy_queries, ex.region_size(), ex.stats.elapsed_s);
        return ex;
    }

    void save_checkpoint(Explanation& ex) const {
        if (!ex.continuation) {
            spdlog::info("the region search ended without a stop; no checkpoint written");
            return;
        }
        write_checkpoint(checkpoint_, key_, *ex.continuation, overwrite_);
        spdlog::info("stopped ({}); checkpoint {} written: continue with --resume-from {} and larger limits",
                     to_string(*ex.stopped), checkpoint_, checkpoint_);
        ex.continuation.reset();
    }

    // The report, the picture and the mask are all staged, then all renamed:
    // a failure or a signal on the way leaves none of them.
    void write_outputs(const Explanation& ex) const {
        const bool to_stdout = output_.empty() || output_ == "-";
        const ReportInput in{spec_,
                             file_,
                             options_,
                             ex,
                             region_output_,
                             mask_,
                             policy_object_->settings(),
                             to_stdout && ::isatty(STDOUT_FILENO),
                             decision_margin(*policy_object_, spec_, ex.seed, ex.seed_action)};
        const std::string report = write_report(format_kind_, in);
        std::vector<PendingOutput> staged;
        if (!render_.empty())
            staged.push_back(picture_output(render_, "--render", spec_,
                                            format_kind_ == ReportFormat::json ? report : json_report(in),
                                            RenderOptions{.arrows = arrows_}, "--render", overwrite_));
        if (!mask_.empty()) {
            const auto started = std::chrono::steady_clock::now();
            staged.push_back(region_mask_output(mask_, spec_.space, region_states(spec_.space, ex), overwrite_));
            staged.push_back(state_indices_output(minimal_path(mask_), ex.minimal, overwrite_));
            spdlog::debug("mask: {} states and {} minimal counterfactuals written in {:.3f} s", spec_.space.size,
                          ex.minimal.size(),
                          std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
        }
        if (!to_stdout) staged.emplace_back(output_, overwrite_, report);
        if (g_interrupted.load() && !partial_on_interrupt_) throw Interrupted{};
        commit_all(staged);
        if (to_stdout) std::cout << report << std::flush;
        const std::size_t others = staged.size() - (to_stdout ? 0 : 1);
        spdlog::debug("{} report of {} bytes written{}", to_string(format_kind_), report.size(),
                      others ? fmt::format(", and {} more files", others) : "");
    }

    PolicyFlags policy_;
    SearchFlags search_;
    std::string state_, format_, output_, render_, checkpoint_, resume_from_;
    bool overwrite_ = false, partial_on_interrupt_ = false, quiet_ = false, arrows_ = false;
    std::optional<ProgressLine> progress_;

    Spec spec_;
    PolicyFile file_;
    PolicyOptions popt_;
    StateIndex seed_ = 0;
    std::unique_ptr<StateFilter> validity_;
    SearchOptions options_;
    ReportFormat format_kind_ = ReportFormat::json;
    RegionOutput region_output_ = RegionOutput::automatic;
    std::string mask_;
    CheckpointKey key_;
    std::optional<Continuation> from_;
    std::unique_ptr<Policy> policy_object_;
};

}  // namespace

std::unique_ptr<Command> make_explain() { return std::make_unique<Explain>(); }

}  // namespace rrcf::cli
