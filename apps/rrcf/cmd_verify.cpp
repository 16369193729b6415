// rrcf verify: every claim of a stored report checked against a policy.
#include <iostream>

#include "command.hpp"
#include "flags.hpp"
#include "rrcf/output.hpp"
#include "rrcf/verify.hpp"

namespace rrcf::cli {

namespace {

constexpr int kExitFalseClaim = 1;

class Verify final : public Command {
public:
    void add_flags(CLI::App& cmd) override {
        require(cmd.add_option("report", report_, "a report written by rrcf explain or rrcf batch"));
        policy_.add(cmd, [this](CLI::Option* o) { return require(o); });
        cmd.get_option("--backend")
            ->description("auto (default: the runtime the report names, opencv for older reports) | opencv | native");
    }

    int run() override {
        const Spec spec = policy_.load_spec();
        const PolicyFile file = identify_policy_file(policy_.policy, policy_.policy_format);
        const StoredReport report =
            read_report(read_text_file(report_, "give a report written by rrcf explain"), spec, report_);
        const auto policy = load_policy(spec, file, options_to_reproduce(report, policy_.options()));
        const VerifyResult r = verify_report(spec, *policy, report);
        for (const std::string& line : r.checked) std::cout << "holds        " << line << "\n";
        for (const std::string& line : r.unchecked) std::cout << "not checked  " << line << "\n";
        if (!r.holds) {
            std::cout << "FALSE        " << r.false_claim << "\n"
                      << report_ << ": a claim does not hold for " << file.path << "\n"
                      << std::flush;
            return kExitFalseClaim;
        }
        std::cout << report_ << ": every claim checked holds for " << file.path << " (" << r.checked.size()
                  << " claims, " << r.policy_answers << " policy answers)\n"
                  << std::flush;
        return 0;
    }

private:
    std::string report_;
    PolicyFlags policy_;
};

}  // namespace

std::unique_ptr<Command> make_verify() { return std::make_unique<Verify>(); }

}  // namespace rrcf::cli
