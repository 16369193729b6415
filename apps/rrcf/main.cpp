// The rrcf command line: finds the command in the table (commands.cpp), parses
// its flags, runs it, and turns every error into one line on stderr.
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include <iostream>

#include "command.hpp"
#include "flags.hpp"
#include "rrcf/version.hpp"

namespace rrcf::cli {

namespace {

// A command-line mistake, printed as "command line: <what> (<hint>)".
struct UsageError {
    std::string what, hint;
};

std::vector<std::string> command_names() {
    std::vector<std::string> names;
    for (const CommandInfo& c : commands()) names.emplace_back(c.name);
    names.emplace_back("help");
    return names;
}

std::string help_hint(const std::string& command) {
    return command.empty() ? "see rrcf --help" : "see rrcf " + command + " --help";
}

// The first word that is not a flag (nor the value of --log-level): the command.
std::string command_word(int argc, char** argv) {
    for (int i = 1; i < argc; ++i) {
        const std::string arg = argv[i];
        if (arg == "--log-level")
            ++i;
        else if (arg.empty() || arg[0] != '-')
            return arg;
    }
    return {};
}

std::string command_list() {
    std::string list;
    for (const std::string& n : command_names()) list += (list.empty() ? "" : ", ") + n;
    return "commands: " + list + "; see rrcf --help";
}

void check_command_word(const std::string& word) {
    const std::vector<std::string> names = command_names();
    if (word.empty() || std::find(names.begin(), names.end(), word) != names.end()) return;
    throw UsageError{"unknown command '" + word + "'", did_you_mean(word, names) + command_list()};
}

// The first --flag that `cmd` (or the top level) does not know, with a suggestion.
void check_flags(const CLI::App& app, const CLI::App& cmd, int argc, char** argv) {
    std::vector<std::string> known;
    for (const CLI::App* level : {&app, &cmd})
        for (const CLI::Option* o : level->get_options())
            for (const std::string& name : o->get_lnames()) known.push_back("--" + name);
    for (int i = 1; i < argc; ++i) {
        std::string arg = argv[i];
        if (arg == "--") break;
        if (arg.rfind("--", 0) != 0) continue;
        arg = arg.substr(0, arg.find('='));
        if (std::find(known.begin(), known.end(), arg) == known.end())
            throw UsageError{"unknown option '" + arg + "' for " + cmd.get_name(),
                             did_you_mean(arg, known) + help_hint(cmd.get_name())};
    }
}

// `rrcf help`: every command of the table, with its summary.
std::string commands_help() {
    std::string out =
        "rrcf: robustness regions and minimal counterfactuals of one policy decision\n\n"
        "Usage: rrcf [--log-level LEVEL] [-v] COMMAND [FLAGS]\n\nCommands:\n";
    for (const CommandInfo& c : commands()) {
        std::string name = c.name;
        name.resize(10, ' ');
        out += "  " + name + c.summary + "\n";
    }
    return out +
           "  help      this list, or one command's flags: rrcf help explain\n\n"
           "rrcf COMMAND --help shows a command's flags; docs/usage.md has them all.\n";
}

void setup_logging(const std::string& level, bool verbose, bool quiet) {
    auto logger = spdlog::stderr_logger_mt("rrcf");
    logger->set_pattern("rrcf: %v");
    spdlog::set_default_logger(logger);
    spdlog::level::level_enum l = spdlog::level::from_str(level);
    if (verbose) l = spdlog::level::debug;
    if (quiet) l = spdlog::level::warn;
    spdlog::set_level(l);
}

std::string one_line(std::string text) {
    for (char& c : text)
        if (c == '\n') c = ' ';
    while (!text.empty() && text.back() == ' ') text.pop_back();
    return text;
}

int run(int argc, char** argv) {
    CLI::App app{"rrcf: robustness regions and minimal counterfactuals of one policy decision"};
    app.set_version_flag("--version", std::string("rrcf ") + kVersion);
    app.require_subcommand(0, 1);
    std::string log_level = "info";
    bool verbose = false;
    app.add_option("--log-level", log_level, "trace|debug|info|warn|error|off (default info)")
        ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}));
    app.add_flag("-v,--verbose", verbose, "log each phase with its timing (debug messages)");
    app.fallthrough();  // -v and --log-level after the command word too: rrcf explain -v ...

    std::vector<std::pair<CLI::App*, std::unique_ptr<Command>>> table;
    for (const CommandInfo& info : commands()) {
        CLI::App* sub = app.add_subcommand(info.name, info.summary);
        auto command = info.make();
        command->add_flags(*sub);
        table.emplace_back(sub, std::move(command));
    }
    std::string help_topic;
    CLI::App* help = app.add_subcommand("help", "show the commands, or one command's flags: rrcf help explain");
    help->add_option("command", help_topic, "a command");

    const std::string word = command_word(argc, argv);
    check_command_word(word);
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        for (const auto& [sub, command] : table)
            if (sub->get_name() == word) check_flags(app, *sub, argc, argv);
        throw UsageError{one_line(e.what()), help_hint(word)};
    }

    if (*help || word.empty()) {
        if (word.empty()) throw UsageError{"a command is needed", command_list()};
        check_command_word(help_topic);
        for (const auto& [sub, command] : table)
            if (sub->get_name() == help_topic) return std::cout << sub->help("rrcf") << std::flush, 0;
        std::cout << commands_help() << std::flush;
        return 0;
    }
    for (auto& [sub, command] : table) {
        if (!*sub) continue;
        if (const std::vector<std::string> missing = command->missing(); !missing.empty()) {
            std::string list;
            for (std::size_t i = 0; i < missing.size(); ++i)
                list += (i == 0 ? "" : i + 1 == missing.size() ? " and " : ", ") + missing[i];
            throw UsageError{word + " needs " + list, help_hint(word)};
        }
        setup_logging(log_level, verbose, command->quiet());
        if (command->interruptible()) catch_signals();  // else SIGINT ends the process at once
        return command->run();
    }
    return 0;
}

}  // namespace

}  // namespace rrcf::cli

int main(int argc, char** argv) {
    try {
        return rrcf::cli::run(argc, argv);
    } catch (const rrcf::cli::UsageError& e) {
        std::cerr << "rrcf: error: command line: " << e.what << " (" << e.hint << ")\n";
    } catch (const rrcf::InterruptedError& e) {
        std::cerr << "rrcf: error: " << e.one_line() << "\n";
        return rrcf::cli::kExitInterrupted;
    } catch (const rrcf::Error& e) {
        std::cerr << "rrcf: error: " << e.one_line() << "\n";
    } catch (const std::exception& e) {
        std::cerr << "rrcf: error: rrcf: " << e.what() << " (this is a bug if the input was valid)\n";
    }
    return rrcf::cli::kExitError;
}
