// rrcf diff: two reports or batch directories compared by explanation.
#include <iostream>

#include "command.hpp"
#include "rrcf/diff.hpp"

namespace rrcf::cli {

namespace {

class Diff final : public Command {
public:
    void add_flags(CLI::App& cmd) override {
        require(cmd.add_option("a", a_, "report or batch directory"));
        require(cmd.add_option("b", b_, "report or batch directory"));
    }

    int run() override {
        const DiffResult r = diff_explanations(a_, b_);
        std::cout << r.text << std::flush;
        return r.equal ? 0 : 1;
    }

private:
    std::string a_, b_;
};

}  // namespace

std::unique_ptr<Command> make_diff() { return std::make_unique<Diff>(); }

}  // namespace rrcf::cli
