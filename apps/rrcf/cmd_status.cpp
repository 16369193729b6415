// rrcf status: done, failed and pending seeds of batch directories.
#include <iostream>

#include "command.hpp"
#include "flags.hpp"
#include "rrcf/batch_status.hpp"
#include "rrcf/error.hpp"

namespace rrcf::cli {

namespace {

class Status final : public Command {
public:
    void add_flags(CLI::App& cmd) override {
        require(cmd.add_option("dirs", dirs_, "batch directories, or directories holding them (results/)"));
        cmd.add_option("--format", format_, name_bars<StatusFormat>() + " (default text)");
    }

    int run() override {
        const StatusFormat format = parse_named<StatusFormat>(format_, "--format");
        const std::vector<BatchStatus> statuses = batch_status(dirs_);
        std::cout << write_status(format, statuses) << std::flush;
        for (const BatchStatus& s : statuses)
            if (!s.finished || s.pending) return 1;
        return 0;
    }

private:
    std::vector<std::string> dirs_;
    std::string format_ = "text";
};

}  // namespace

std::unique_ptr<Command> make_status() { return std::make_unique<Status>(); }

}  // namespace rrcf::cli
