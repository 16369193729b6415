// libFuzzer target: the checkpoint reader on arbitrary bytes, and resuming the
// search from whatever it accepts (on the shared small spec, a fixed policy).
#include <stdexcept>

#include "fuzz_common.hpp"
#include "rrcf/checkpoint.hpp"
#include "rrcf/error.hpp"

namespace {
class Parity final : public rrcf::Policy {
public:
    void act(std::span<const rrcf::StateIndex> states, std::span<rrcf::ActionId> actions) override {
        for (std::size_t i = 0; i < states.size(); ++i) actions[i] = static_cast<rrcf::ActionId>(states[i] % 5 == 0);
    }
};
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const rrcf::Spec& spec = fuzz_spec();
    rrcf::CheckpointKey key;
    key.mode = "exact";
    key.seed = 1;  // as in the corpus
    try {
        const rrcf::Continuation c = rrcf::read_checkpoint(fuzz_file(data, size, ".ckpt"), key);
        Parity policy;
        rrcf::SearchOptions options;
        options.max_memory = std::uint64_t{1} << 28;
        rrcf::resume(spec.space, policy, c, options);
    } catch (const rrcf::Error& e) {
        fuzz_last_error() = e.one_line();
    } catch (const std::invalid_argument& e) {
        fuzz_last_error() = e.what();
    }
    return 0;
}
