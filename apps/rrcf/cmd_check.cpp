// rrcf check: a spec alone, or a spec and a policy together, before a long run.
#include <cstdio>
#include <iostream>

#include "command.hpp"
#include "flags.hpp"
#include "rrcf/check.hpp"
#include "rrcf/state.hpp"
#include "rrcf/validity.hpp"

namespace rrcf::cli {

namespace {

class Check final : public Command {
public:
    void add_flags(CLI::App& cmd) override {
        policy_.add(
            cmd, [this](CLI::Option* o) { return require(o); }, /*policy_required=*/false);
        cmd.add_option("--observation", observations_,
                       "a network policy: print the vector it is fed for STATE (repeatable; 'all': every valid "
                       "state), one JSON line each, instead of the check");
    }

    int run() override {
        const Spec spec = policy_.load_spec();
        if (policy_.policy.empty()) {
            std::cout << check_spec_text(spec, check_spec(spec)) << std::flush;
            return 0;
        }
        const PolicyFile file = identify_policy_file(policy_.policy, policy_.policy_format);
        if (!observations_.empty() && file.format != "onnx")
            throw Error("--observation", "shows what a network is fed", "give an .onnx policy");
        const CheckResult result = check_policy(spec, file, policy_.options());
        if (observations_.empty()) {
            std::cout << check_text(spec, file, result) << std::flush;
            return 0;
        }
        print_observations(spec, result.network->observation);
        return 0;
    }

private:
    static constexpr StateIndex kMaxListed = 1'000'000;

    // {"state": "(x=1,y=2,dir=down)", "observation": [1, 10, 0, 1, ...]} per state, as float32 feeds it.
    void print_observations(const Spec& spec, const Observation& obs) const {
        std::vector<StateIndex> states;
        const auto validity = make_state_filter(spec.space, spec.validity);
        for (const std::string& text : observations_)
            if (text == "all") {
                if (spec.space.size > kMaxListed)
                    throw Error("--observation", "all would print " + std::to_string(spec.space.size) + " states",
                                "name the states instead");
                for (StateIndex s = 0; s < spec.space.size; ++s)
                    if (!validity || validity->valid(s)) states.push_back(s);
            } else {
                states.push_back(parse_state(spec.space, text, "--observation"));
            }
        std::vector<float> row(observation_size(obs, spec.space));
        std::string line;
        for (const StateIndex s : states) {
            encode(obs, spec.space, s, row.data());
            line = "{\"state\": \"";
            for (const char c : state_text(spec.space, s)) line += c == '"' || c == '\\' ? std::string{'\\', c} : std::string{c};
            line += "\", \"observation\": [";
            char number[32];
            for (std::size_t i = 0; i < row.size(); ++i) {
                std::snprintf(number, sizeof number, "%s%.9g", i ? ", " : "", static_cast<double>(row[i]));
                line += number;
            }
            std::cout << line << "]}\n";
        }
        std::cout << std::flush;
    }

    PolicyFlags policy_;
    std::vector<std::string> observations_;
};

}  // namespace

std::unique_ptr<Command> make_check() { return std::make_unique<Check>(); }

}  // namespace rrcf::cli
