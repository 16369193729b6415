// rrcf render: a report drawn as SVG, HTML or PNG panels of the grid.
#include <iostream>

#include "command.hpp"
#include "flags.hpp"
#include "rrcf/output.hpp"
#include "rrcf/report_reader.hpp"

namespace rrcf::cli {

namespace {

class Render final : public Command {
public:
    void add_flags(CLI::App& cmd) override {
        require(cmd.add_option("report", report_, "a report written by rrcf explain or rrcf batch"));
        cmd.add_option("--spec", spec_, "the spec, for its render: block (default: the report's own factors)");
        cmd.add_option("--output,-o", output_, "out.svg, out.html or out.png (default: SVG on standard output)")
            ->check(kFileName);
        cmd.add_option("--show", show_, name_bars<RenderShow>() + " (default both)");
        cmd.add_option("--policy", policy_, "draw this policy's action in every cell, lightly, underneath");
        cmd.add_option("--policy-format", policy_format_, policy_format_names() + " (default: from the extension)");
        cmd.add_option("--agent", agent_, "Markov games: whose actions --policy draws");
        cmd.add_flag("--overwrite", overwrite_, "replace an existing --output file");
        cmd.add_flag("--arrows", arrows_, "an arrow for each state's action where the picture shows it");
        cmd.add_option("--scale", scale_, "a PNG's size: this many pixels per unit of the SVG (0.25 to 8; default 1)")
            ->check(CLI::Range(0.25, 8.0));
    }

    // A signal while drawing leaves no file (and no temporary one) behind.
    bool interruptible() const override { return true; }

    int run() override {
        const bool to_stdout = output_.empty() || output_ == "-";
        if (!to_stdout) {
            picture_format_of(output_, "--output");
            check_output_path(output_, overwrite_);
        }
        const std::string report = read_text_file(report_, "give a report written by rrcf explain");
        const Spec spec = spec_.empty() ? spec_from_report(report, report_) : load_spec(spec_);
        RenderOptions o;
        o.show = parse_named<RenderShow>(show_, "--show");
        o.scale = scale_;
        o.arrows = arrows_;
        if (arrows_) check_arrows(spec, "--arrows");
        if (scale_ != 1 && (to_stdout || picture_format_of(output_, "--output") != PictureFormat::png))
            throw Error("--scale", "sizes a PNG only", "name the --output file .png, or drop --scale");
        if (!policy_.empty()) {
            PolicyOptions popt;
            popt.agent = agent_;
            popt.interrupt = &g_interrupted;
            o.policy = all_actions(spec, identify_policy_file(policy_, policy_format_), popt);
            o.policy_name = policy_;
        }
        if (to_stdout) {
            const std::string svg = render_svg(spec, report, o, report_);
            if (g_interrupted.load()) return interrupted();
            std::cout << svg << std::flush;
            return 0;
        }
        PendingOutput picture = picture_output(output_, "--output", spec, report, o, report_, overwrite_);
        if (g_interrupted.load()) return interrupted();
        picture.commit();
        return 0;
    }

private:
    static int interrupted() {
        std::cerr << "rrcf: error: render: interrupted; nothing written\n";
        return kExitInterrupted;
    }

    std::string report_, spec_, output_, show_ = "both", policy_, policy_format_, agent_;
    double scale_ = 1;
    bool overwrite_ = false, arrows_ = false;
};

}  // namespace

std::unique_ptr<Command> make_render() { return std::make_unique<Render>(); }

}  // namespace rrcf::cli
