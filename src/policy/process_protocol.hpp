#pragma once
// The protocol rrcf.policy/1 of process policies (docs/policies.md#process-policies)
// as bytes (private to src/): what rrcf writes to the program and how its
// answers are read. Pure functions, no process: every reader throws
// ProtocolError saying what the program did wrong ("wrote ..."), and the
// caller adds the program's stderr. Thread-compatible.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "rrcf/names.hpp"
#include "rrcf/spec.hpp"

namespace rrcf::protocol {

inline constexpr const char* kName = "rrcf.policy/1";
inline constexpr std::size_t kMaxHelloLine = std::size_t{1} << 20;  // a handshake reply past this is garbage
inline constexpr int kMaxDepth = 8;                                 // of JSON nesting in any reply line
inline constexpr std::size_t kMaxName = 200;                        // bytes of the program's name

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
// Whether `reply` holds a whole handshake line (or more than kMaxHelloLine bytes without one).
bool hello_complete(std::string_view reply);
// The program's handshake line; throws ProtocolError.
Hello read_hello(std::string_view reply);

// Request `id` (1, 2, ...; the answer must carry it back) for `states`, in
// the framing. Positions are 32-bit: see too_large_factor.
void encode(Framing framing, const Space& space, std::uint32_t id, std::span<const StateIndex> states,
            std::string& out);
// Whether `reply` is a complete answer to a request of n states (or, in the
// JSON framing, longer than any answer to it could be).
bool complete(Framing framing, const Spec& spec, std::string_view reply, std::size_t n);
// The answer's actions; throws ProtocolError for another id, a wrong count,
// extra bytes, garbage, an unknown label or an index outside the spec's actions.
void decode(Framing framing, const Spec& spec, std::string_view reply, std::uint32_t id,
            std::span<const StateIndex> states, std::span<ActionId> actions);

// The first factor with more values than 32-bit positions can give, or nullptr.
const Factor* too_large_factor(const Space& space);

}  // namespace rrcf::protocol
