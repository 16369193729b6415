// The table of subcommands. To add one: write cmd_<name>.cpp with a make_<name>()
// returning its Command, declare it below, add its row, and list the file in
// CMakeLists.txt.
#include "command.hpp"

namespace rrcf::cli {

std::unique_ptr<Command> make_explain();
std::unique_ptr<Command> make_batch();
std::unique_ptr<Command> make_check();
std::unique_ptr<Command> make_render();
std::unique_ptr<Command> make_verify();
std::unique_ptr<Command> make_diff();
std::unique_ptr<Command> make_merge();
std::unique_ptr<Command> make_atlas();
std::unique_ptr<Command> make_compare();
std::unique_ptr<Command> make_status();

const std::vector<CommandInfo>& commands() {
    static const std::vector<CommandInfo> kCommands = {
        {"explain", "explain one decision: robustness region and minimal counterfactuals", make_explain},
        {"batch", "explain every seed of a list: parallel, resumable, shardable", make_batch},
        {"atlas", "every state at once: each one's action, region and rho (the whole policy's map)", make_atlas},
        {"compare", "policies side by side: per seed, and over every state with --all", make_compare},
        {"check", "check a spec and a policy together: sizes, tensors, action histogram", make_check},
        {"render", "draw a report as SVG, HTML or PNG panels of the grid", make_render},
        {"verify", "check every claim of a report against the policy, without searching (exit 1 when one is false)",
         make_verify},
        {"diff", "compare two reports or batch directories by explanation (exit 1 when they differ)", make_diff},
        {"merge", "join shard outputs into one batch directory", make_merge},
        {"status", "done, failed and pending seeds of batch directories (exit 1 while any is pending)", make_status},
    };
    return kCommands;
}

std::vector<std::string> Command::missing() const {
    std::vector<std::string> out;
    for (const CLI::Option* o : required_)
        if (o->count() == 0) out.push_back(o->get_name(false, true).empty() ? o->get_name() : o->get_name(false, true));
    return out;
}

CLI::Option* Command::require(CLI::Option* option) {
    required_.push_back(option);
    return option->description(option->get_description() + " (required)");
}

}  // namespace rrcf::cli
