// rrcf explain: one decision's robustness region and minimal counterfactuals.
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <iostream>

#include "command.hpp"
#include "flags.hpp"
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
        search_.add(cmd);
        cmd.add_option(
            "--format", format_,
            name_bars<ReportFormat>() + " (default: text on a terminal, else json; or from --output's extension)");
        cmd.add_option("--output,-o", output_, "write the report to FILE (atomically)");
        cmd.add_flag("--overwrite", overwrite_, "replace an existing --output file");
        cmd.add_option("--jobs,-j", search_.jobs, "threads expanding the search (default 1)")->check(kCount);
        cmd.add_option("--render", render_, "also draw the explanation: out.svg or out.html");
        cmd.add_option("--checkpoint", checkpoint_,
                       "on a budget, time, memory or interrupt stop, save the search to FILE for --resume-from");
        cmd.add_option("--resume-from", resume_from_,
                       "go on from a checkpoint written by --checkpoint (same spec, policy, state, mode, bounds)");
        cmd.add_flag("--partial-on-interrupt", partial_on_interrupt_,
                     "on SIGINT/SIGTERM write the report reached so far (stopped: interrupted)");
    }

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
        spec_ = load_spec(policy_.spec);
        file_ = identify_policy_file(policy_.policy, policy_.policy_format);
        popt_ = policy_.options();
        seed_ = parse_state(spec_.space, state_, "--state");
        if (auto why = invalid_reason(spec_.space, spec_.validity, seed_))
            throw Error("--state", "the seed state " + *why, "give a valid state");
        validity_ = make_state_filter(spec_.space, spec_.validity);
        options_ = search_.options(popt_, spec_);
        options_.interrupt = &g_interrupted;
        options_.validity = validity_.get();
        format_kind_ = report_format();
        region_output_ = search_.output();
        if (region_output_ == RegionOutput::mask) {
            if (output_.empty() || output_ == "-")
                throw Error("--region-output", "mask needs --output FILE", "the mask is written next to the report");
            mask_ = std::filesystem::path(output_).replace_extension(".region.npy").string();
        }
        if (!render_.empty()) check_picture_size(spec_);
        // Every output is checked before the search, not found unusable after it.
        for (const std::string& path : {output_ == "-" ? std::string() : output_, render_, mask_, checkpoint_})
            if (!path.empty()) check_output_path(path, overwrite_);
        key_ = checkpoint_key(spec_, file_, popt_, seed_, options_);
        options_.keep_continuation = !checkpoint_.empty();
        if (!resume_from_.empty()) from_ = read_checkpoint(resume_from_, key_);
    }

    ReportFormat report_format() const {
        std::string f = format_;
        if (f.empty() && !output_.empty()) {
            const std::string ext = std::filesystem::path(output_).extension().string();
            f = ext == ".csv" ? "csv" : ext == ".txt" ? "text" : "json";
        }
        if (f.empty()) f = ::isatty(STDOUT_FILENO) ? "text" : "json";
        return parse_named<ReportFormat>(f, "--format");
    }

    Explanation search() {
        const auto load_started = std::chrono::steady_clock::now();
        policy_object_ = with_test_signal(load_policy(spec_, file_, popt_));
        const double load_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - load_started).count();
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
        const ReportInput in{spec_, file_, options_, ex, region_output_, mask_, policy_object_->settings()};
        const std::string report = write_report(format_kind_, in);
        std::vector<PendingOutput> staged;
        if (!render_.empty())
            staged.push_back(picture_output(render_, spec_,
                                            format_kind_ == ReportFormat::json ? report : json_report(in), {},
                                            "--render", overwrite_));
        if (!mask_.empty()) staged.push_back(region_mask_output(mask_, spec_.space, ex.region, overwrite_));
        const bool to_stdout = output_.empty() || output_ == "-";
        if (!to_stdout) staged.emplace_back(output_, overwrite_, report);
        if (g_interrupted.load() && !partial_on_interrupt_) throw Interrupted{};
        for (PendingOutput& p : staged) p.commit();
        if (to_stdout) std::cout << report << std::flush;
    }

    PolicyFlags policy_;
    SearchFlags search_;
    std::string state_, format_, output_, render_, checkpoint_, resume_from_;
    bool overwrite_ = false, partial_on_interrupt_ = false;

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
