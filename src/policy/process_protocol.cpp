#include "policy/process_protocol.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <bit>
#include <cstring>

namespace rrcf::protocol {

namespace {

using Json = nlohmann::json;

std::string shown(std::string_view text) {
    std::string out = "'";
    for (unsigned char c : text.substr(0, 60)) out += c < 0x20 || c >= 0x7f ? '?' : static_cast<char>(c);
    return out + (text.size() > 60 ? "...'" : "'");
}

// The one JSON line of a reply: nothing after it, a JSON value.
Json json_line(std::string_view reply, const char* what) {
    const std::size_t nl = reply.find('\n');
    if (nl == std::string_view::npos) throw ProtocolError{"wrote a " + std::string(what) + " line longer than 64 MiB"};
    if (nl + 1 != reply.size()) throw ProtocolError{"wrote more than one line as its " + std::string(what)};
    std::string_view line = reply.substr(0, nl);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    Json j = Json::parse(line.begin(), line.end(), nullptr, false);
    if (j.is_discarded()) throw ProtocolError{"wrote " + shown(line) + " as its " + what + ", not JSON"};
    return j;
}

void put32(std::string& out, std::uint32_t v) {
    if constexpr (std::endian::native == std::endian::big) v = __builtin_bswap32(v);
    char bytes[4];
    std::memcpy(bytes, &v, 4);
    out.append(bytes, 4);
}

ActionId checked(const Spec& spec, std::int64_t a, StateIndex s) {
    if (a < 0 || static_cast<std::uint64_t>(a) >= spec.actions.size())
        throw ProtocolError{"chose action " + std::to_string(a) + " for state " + state_text(spec.space, s) +
                            ", outside the " + std::to_string(spec.actions.size()) + " declared actions"};
    return static_cast<ActionId>(a);
}

void decode_binary(const Spec& spec, std::string_view reply, std::span<const StateIndex> states,
                   std::span<ActionId> actions) {
    const std::size_t expected = states.size() * 4;
    if (reply.size() > expected)
        throw ProtocolError{"wrote " + std::to_string(reply.size() - expected) + " bytes more than the " +
                            std::to_string(states.size()) + " actions asked"};
    if (reply.size() < expected)
        throw ProtocolError{"wrote " + std::to_string(reply.size()) + " bytes for " + std::to_string(states.size()) +
                            " actions of 4 bytes"};
    for (std::size_t i = 0; i < states.size(); ++i) {
        std::uint32_t raw;
        std::memcpy(&raw, reply.data() + 4 * i, 4);
        if constexpr (std::endian::native == std::endian::big) raw = __builtin_bswap32(raw);
        actions[i] = checked(spec, static_cast<std::int32_t>(raw), states[i]);
    }
}

void decode_json(const Spec& spec, std::string_view reply, std::span<const StateIndex> states,
                 std::span<ActionId> actions) {
    const Json answer = json_line(reply, "answer");
    if (!answer.is_array() || answer.size() != states.size())
        throw ProtocolError{"answered " + std::to_string(states.size()) + " states with " +
                            (answer.is_array() ? std::to_string(answer.size()) + " actions"
                                               : shown(reply.substr(0, reply.find('\n'))))};
    for (std::size_t i = 0; i < states.size(); ++i) {
        const Json& a = answer[i];
        if (a.is_number_integer()) {
            actions[i] = checked(spec, a.get<std::int64_t>(), states[i]);
        } else if (a.is_string()) {
            const auto it = std::find(spec.actions.begin(), spec.actions.end(), a.get<std::string>());
            if (it == spec.actions.end())
                throw ProtocolError{"chose the unknown action " + a.dump() + " for state " +
                                    state_text(spec.space, states[i])};
            actions[i] = static_cast<ActionId>(it - spec.actions.begin());
        } else {
            throw ProtocolError{"answered " + shown(a.dump()) + " for state " + state_text(spec.space, states[i]) +
                                ", not an action index or label"};
        }
    }
}

}  // namespace

std::string handshake(const Spec& spec, std::optional<std::size_t> agent) {
    Json factors = Json::array();
    for (std::size_t j = 0; j < spec.space.factors.size(); ++j) {
        const Factor& f = spec.space.factors[j];
        Json factor = {{"name", f.name},
                       {"kind", to_string(f.kind)},
                       {"size", f.size},
                       {"stride", spec.space.strides[j]},
                       {"frozen", f.frozen}};
        if (f.kind == FactorKind::numeric) factor["lo"] = f.lo;
        if (!f.labels.empty()) factor["labels"] = f.labels;
        factors.push_back(std::move(factor));
    }
    Json hello = {{"protocol", kName},  {"spec", spec.name},       {"states", spec.space.size},
                  {"factors", factors}, {"actions", spec.actions}, {"framings", {"binary", "json"}},
                  {"agent", nullptr}};
    if (agent && !spec.agents.empty()) hello["agent"] = {{"index", *agent}, {"name", spec.agents[*agent]}};
    return hello.dump() + "\n";
}

bool has_line(std::string_view reply) { return reply.find('\n') != std::string_view::npos || reply.size() > kMaxLine; }

Hello read_hello(std::string_view reply) {
    const Json j = json_line(reply, "handshake");
    if (!j.is_object() || !j.contains("protocol"))
        throw ProtocolError{"answered the handshake with " + shown(reply.substr(0, reply.find('\n'))) +
                            ", not {\"protocol\": \"" + kName + "\", ...}"};
    if (j["protocol"] != kName)
        throw ProtocolError{"speaks protocol " + j["protocol"].dump().substr(0, 60) + ", rrcf speaks " + kName};
    Hello hello;
    const Json framing = j.value("framing", Json("binary"));
    const auto f = framing.is_string() ? from_name<Framing>(framing.get<std::string>()) : std::nullopt;
    if (!f)
        throw ProtocolError{"asked for framing " + framing.dump().substr(0, 60) +
                            "; rrcf offers \"binary\" and \"json\""};
    hello.framing = *f;
    if (j.contains("name")) {
        if (!j["name"].is_string()) throw ProtocolError{"gave a name that is not a string"};
        hello.name = j["name"].get<std::string>().substr(0, 200);
    }
    return hello;
}

void encode(Framing framing, const Space& space, std::span<const StateIndex> states, std::string& out) {
    const std::size_t k = space.factors.size();
    out.clear();
    if (framing == Framing::binary) {  // u32 count, then count x factors u32 positions, little-endian
        out.reserve(4 + states.size() * k * 4);
        put32(out, static_cast<std::uint32_t>(states.size()));
        for (StateIndex s : states)
            for (std::size_t j = 0; j < k; ++j) put32(out, static_cast<std::uint32_t>(position(space, s, j)));
        return;
    }
    out += '[';  // one line [[p0,p1,...],...]
    for (std::size_t i = 0; i < states.size(); ++i) {
        out += i ? ",[" : "[";
        for (std::size_t j = 0; j < k; ++j) out += (j ? "," : "") + std::to_string(position(space, states[i], j));
        out += ']';
    }
    out += "]\n";
}

bool complete(Framing framing, std::string_view reply, std::size_t n) {
    return framing == Framing::binary ? reply.size() >= 4 * n : has_line(reply);
}

void decode(Framing framing, const Spec& spec, std::string_view reply, std::span<const StateIndex> states,
            std::span<ActionId> actions) {
    framing == Framing::binary ? decode_binary(spec, reply, states, actions)
                               : decode_json(spec, reply, states, actions);
}

void check_space(const Space& space) {
    for (const Factor& f : space.factors)
        if (f.size > (std::uint64_t{1} << 32))
            throw ProtocolError{"cannot be asked: factor '" + f.name +
                                "' has more than 2^32 values, and the protocol sends 32-bit positions"};
}

}  // namespace rrcf::protocol
