#pragma once
// A subcommand of rrcf: its flags (bound to its own members) and what it does.
// The table of commands is in commands.cpp; main.cpp only dispatches.
#include <CLI/CLI.hpp>

#include <memory>
#include <string>
#include <vector>

namespace rrcf::cli {

constexpr int kExitError = 2;
constexpr int kExitInterrupted = 130;

class Command {
public:
    virtual ~Command() = default;
    // Declares the flags on `cmd`; options passed to require() must be given.
    virtual void add_flags(CLI::App& cmd) = 0;
    // The exit code; throws rrcf::Error for bad input.
    virtual int run() = 0;
    // Warnings only (batch --quiet).
    virtual bool quiet() const { return false; }
    // Stops cleanly on SIGINT/SIGTERM (g_interrupted); other commands just end.
    virtual bool interruptible() const { return false; }

    // The required options not given, for one error that names them all.
    std::vector<std::string> missing() const;

protected:
    CLI::Option* require(CLI::Option* option);

private:
    std::vector<CLI::Option*> required_;
};

struct CommandInfo {
    const char* name;
    const char* summary;  // one line, for `rrcf --help` and `rrcf help`
    std::unique_ptr<Command> (*make)();
};

// Every command, in the order `rrcf help` lists them.
const std::vector<CommandInfo>& commands();

}  // namespace rrcf::cli
