// rrcf merge: shard directories joined into one batch directory.
#include "command.hpp"
#include "rrcf/batch.hpp"

namespace rrcf::cli {

namespace {

class Merge final : public Command {
public:
    void add_flags(CLI::App& cmd) override {
        require(cmd.add_option("dirs", dirs_, "shard output directories"));
        require(cmd.add_option("--out", out_, "merged batch directory"));
    }

    int run() override {
        merge_batches(dirs_, out_);
        return 0;
    }

private:
    std::vector<std::string> dirs_;
    std::string out_;
};

}  // namespace

std::unique_ptr<Command> make_merge() { return std::make_unique<Merge>(); }

}  // namespace rrcf::cli
