// libFuzzer target: the readers of a policy program's answers (protocol
// rrcf.policy/1) on arbitrary bytes: the handshake line, then the rest as a
// binary and as a JSON answer to a batch of states of the shared small spec.
#include <string>
#include <vector>

#include "fuzz_common.hpp"
#include "policy/process_protocol.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace rrcf;
    const std::string input(reinterpret_cast<const char*>(data), size);
    const std::size_t nl = input.find('\n');
    const std::string hello = nl == std::string::npos ? input : input.substr(0, nl + 1);
    const std::string answer = nl == std::string::npos ? std::string() : input.substr(nl + 1);
    try {
        (void)protocol::read_hello(hello);
    } catch (const protocol::ProtocolError& e) {
        fuzz_last_error() = e.what;
    }
    const Spec& spec = fuzz_spec();
    std::vector<StateIndex> states;
    for (StateIndex s = 0; s < answer.size() / 4 && s < spec.space.size; ++s) states.push_back(s);
    std::vector<ActionId> actions(states.size());
    for (const protocol::Framing framing : {protocol::Framing::binary, protocol::Framing::json}) {
        std::string request;
        protocol::encode(framing, spec.space, 1, states, request);
        if (!protocol::complete(framing, spec, answer, states.size())) continue;
        try {
            protocol::decode(framing, spec, answer, 1, states, actions);
        } catch (const protocol::ProtocolError&) {}
    }
    return 0;
}
