// rrcf check: a spec alone, or a spec and a policy together, before a long run.
#include <iostream>

#include "command.hpp"
#include "flags.hpp"
#include "rrcf/check.hpp"

namespace rrcf::cli {

namespace {

class Check final : public Command {
public:
    void add_flags(CLI::App& cmd) override {
        policy_.add(
            cmd, [this](CLI::Option* o) { return require(o); }, /*policy_required=*/false);
    }

    int run() override {
        const Spec spec = load_spec(policy_.spec);
        if (policy_.policy.empty()) {
            std::cout << check_spec_text(spec, check_spec(spec)) << std::flush;
            return 0;
        }
        const PolicyFile file = identify_policy_file(policy_.policy, policy_.policy_format);
        const CheckResult result = check_policy(spec, file, policy_.options());
        std::cout << check_text(spec, file, result) << std::flush;
        return 0;
    }

private:
    PolicyFlags policy_;
};

}  // namespace

std::unique_ptr<Command> make_check() { return std::make_unique<Check>(); }

}  // namespace rrcf::cli
