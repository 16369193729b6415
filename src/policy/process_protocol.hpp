#pragma once
// The protocol rrcf.policy/1 of process policies (docs/policies.md#process-policies)
// as bytes (private to src/): what rrcf writes to the program and how its
// answers are read. Pure functions, no process: every reader throws
// ProtocolError saying what the program did wrong ("wrote ..."), and the
// caller adds the program's stderr. Thread-compatible.
#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "rrcf/names.hpp"
#include "rrcf/spec.hpp"

namespace rrcf::protocol {

inline constexpr const char* kName = "rrcf.policy/1";
inline constexpr std::size_t kMaxLine = std::size_t{64} << 20;  // a reply line past this is garbage

enum class Framing { binary, json };
inline constexpr Named<Framing> kFramingNames[] = {{Framing::binary, "binary"}, {Framing::json, "json"}};
constexpr NameTable<Framing> names_of(Framing) { return {"framing", kFramingNames}; }

struct ProtocolError {
    std::string what;  // reads after "the policy program "
};

// The program's answer to the handshake.
struct Hello {
    Framing framing = Framing::binary;
    std::string name;  // optional, for the report
};

// rrcf's handshake: one JSON line (the spec's factors and actions, the agent).
std::string handshake(const Spec& spec, std::optional<std::size_t> agent);
// Whether `reply` holds a whole line (or more than kMaxLine bytes without one).
bool has_line(std::string_view reply);
// The program's handshake line; throws ProtocolError.
Hello read_hello(std::string_view reply);

// A batch request in the framing. Positions are 32-bit: factors of more than
// 2^32 values are refused before (check_space).
void encode(Framing framing, const Space& space, std::span<const StateIndex> states, std::string& out);
// Whether `reply` is a complete answer to a batch of n states.
bool complete(Framing framing, std::string_view reply, std::size_t n);
// The answer's actions; throws ProtocolError for a wrong count, extra bytes,
// garbage, an unknown label or an index outside the spec's actions.
void decode(Framing framing, const Spec& spec, std::string_view reply, std::span<const StateIndex> states,
            std::span<ActionId> actions);

// Throws ProtocolError when a factor has too many values for the protocol.
void check_space(const Space& space);

}  // namespace rrcf::protocol
