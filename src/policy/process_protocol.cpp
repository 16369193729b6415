#include "policy/process_protocol.hpp"

#include <nlohmann/json.hpp>

#include "util/json_input.hpp"
#include "util/utf8.hpp"

#include <algorithm>
#include <bit>
#include <cstring>

namespace rrcf::protocol {

namespace {

using Json = nlohmann::ordered_json;  // what json_input reads

std::string shown(std::string_view text) {
    std::string out = "'";
    for (unsigned char c : text.substr(0, 60)) out += c < 0x20 || c >= 0x7f ? '?' : static_cast<char>(c);
    return out + (text.size() > 60 ? "...'" : "'");
}

// The one JSON line of a reply: nothing after it, no NUL, shallow, a JSON value.
Json json_line(std::string_view reply, const char* what, std::size_t limit) {
    const std::size_t nl = reply.find('\n');
    if (nl == std::string_view::npos)
        throw ProtocolError{"wrote a " + std::string(what) + " line longer than " + std::to_string(limit) + " bytes"};
    if (nl + 1 != reply.size()) throw ProtocolError{"wrote more than one line as its " + std::string(what)};
    std::string_view line = reply.substr(0, nl);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.find('\0') != std::string_view::npos)
        throw ProtocolError{"wrote a NUL byte in its " + std::string(what) + " line"};
    try {
        return json_input::parse(line, kMaxDepth);
    } catch (const json_input::Refused& e) {
        if (e.kind == json_input::Refused::Kind::syntax)
            throw ProtocolError{"wrote " + shown(line) + " as its " + what + ", not JSON"};
        throw ProtocolError{"wrote a " + std::string(what) + " " + e.what()};
    }
}

// The longest JSON answer to n states: each action a label (escaped, up to 6
// bytes a byte) or an index, with separators and spaces, plus the envelope.
std::size_t answer_limit(const Spec& spec, std::size_t n) {
    std::size_t longest = 20;
    for (const std::string& a : spec.actions) longest = std::max(longest, 6 * a.size() + 2);
    return 1024 + n * (longest + 8);
}

// A JSON value for a message: short, printable.
std::string shown_json(const Json& value) {
    return value.is_string() ? shown(std::string_view(value.get_ref<const std::string&>()))
                             : shown(std::string_view(value.dump()));
}

std::uint32_t get32(const char* at) {
    std::uint32_t v;
    std::memcpy(&v, at, 4);
    if constexpr (std::endian::native == std::endian::big) v = __builtin_bswap32(v);
    return v;
}

[[noreturn]] void out_of_range(const Spec& spec, const std::string& a, StateIndex s) {
    throw ProtocolError{"chose action " + a + " for state " + state_text(spec.space, s) + ", outside the " +
                        std::to_string(spec.actions.size()) + " declared actions"};
}

ActionId checked(const Spec& spec, std::int64_t a, StateIndex s) {
    if (a < 0 || static_cast<std::uint64_t>(a) >= spec.actions.size()) out_of_range(spec, std::to_string(a), s);
    return static_cast<ActionId>(a);
}

void check_id(std::uint64_t got, std::uint32_t id) {
    if (got != id)
        throw ProtocolError{"answered request " + std::to_string(got) + " when asked request " + std::to_string(id) +
                            " (output nobody asked for, or an answer out of turn)"};
}

// The positions of the states of one request, factor by factor: one division
// per factor for a state, an increment with carry for the state right after the
// one before (materializing and whole-space calls ask states in index order).
// Row-major: the last factor varies fastest.
class PositionRun {
public:
    explicit PositionRun(const Space& space) : space_(space), positions_(space.factors.size()) {}

    const std::vector<std::uint64_t>& of(StateIndex s) {
        if (started_ && s == last_ + 1)
            next();
        else
            compute(s);
        started_ = true;
        last_ = s;
        return positions_;
    }

private:
    void compute(StateIndex s) {
        for (std::size_t j = positions_.size(); j-- > 0;) {
            const std::uint64_t size = space_.factors[j].size;
            positions_[j] = s % size;
            s /= size;
        }
    }
    void next() {
        for (std::size_t j = positions_.size(); j-- > 0;) {
            if (++positions_[j] < space_.factors[j].size) return;
            positions_[j] = 0;
        }
    }

    const Space& space_;
    std::vector<std::uint64_t> positions_;
    StateIndex last_ = 0;
    bool started_ = false;
};

void write32(char* at, std::uint32_t v) {
    if constexpr (std::endian::native == std::endian::big) v = __builtin_bswap32(v);
    std::memcpy(at, &v, 4);
}

void decode_binary(const Spec& spec, std::string_view reply, std::uint32_t id, std::span<const StateIndex> states,
                   std::span<ActionId> actions) {
    const std::size_t expected = 4 + states.size() * 4;
    if (reply.size() > expected)
        throw ProtocolError{"wrote " + std::to_string(reply.size() - expected) + " bytes more than the " +
                            std::to_string(states.size()) + " actions asked"};
    if (reply.size() < expected)
        throw ProtocolError{"wrote " + std::to_string(reply.size()) + " bytes for " + std::to_string(states.size()) +
                            " actions of 4 bytes"};
    check_id(get32(reply.data()), id);
    for (std::size_t i = 0; i < states.size(); ++i) {
        std::uint32_t raw;
        std::memcpy(&raw, reply.data() + 4 + 4 * i, 4);
        if constexpr (std::endian::native == std::endian::big) raw = __builtin_bswap32(raw);
        actions[i] = checked(spec, static_cast<std::int32_t>(raw), states[i]);
    }
}

void decode_json(const Spec& spec, std::string_view reply, std::uint32_t id, std::span<const StateIndex> states,
                 std::span<ActionId> actions) {
    const Json answer = json_line(reply, "answer", answer_limit(spec, states.size()));
    if (!answer.is_object() || !answer.contains("id") || !answer.contains("actions"))
        throw ProtocolError{"answered " + shown(reply.substr(0, reply.find('\n'))) +
                            ", not {\"id\": ..., \"actions\": [...]}"};
    const Json& got = answer["id"];
    if (!got.is_number_unsigned())
        throw ProtocolError{"answered with the id " + shown_json(got) + ", not a request number"};
    check_id(got.get<std::uint64_t>(), id);
    const Json& list = answer["actions"];
    if (!list.is_array() || list.size() != states.size())
        throw ProtocolError{"answered " + std::to_string(states.size()) + " states with " +
                            (list.is_array() ? std::to_string(list.size()) + " actions" : shown_json(list))};
    for (std::size_t i = 0; i < states.size(); ++i) {
        const Json& a = list[i];
        if (a.is_number_unsigned()) {
            if (a.get<std::uint64_t>() >= spec.actions.size()) out_of_range(spec, a.dump(), states[i]);
            actions[i] = static_cast<ActionId>(a.get<std::uint64_t>());
        } else if (a.is_number_integer()) {
            actions[i] = checked(spec, a.get<std::int64_t>(), states[i]);
        } else if (a.is_string()) {
            const auto it = std::find(spec.actions.begin(), spec.actions.end(), a.get_ref<const std::string&>());
            if (it == spec.actions.end())
                throw ProtocolError{"chose the unknown action " + shown_json(a) + " for state " +
                                    state_text(spec.space, states[i])};
            actions[i] = static_cast<ActionId>(it - spec.actions.begin());
        } else {
            throw ProtocolError{"answered " + shown_json(a) + " for state " + state_text(spec.space, states[i]) +
                                ", not an action index or label"};
        }
    }
}

}  // namespace

std::string handshake(const Spec& spec, std::optional<std::size_t> agent) {
    using HelloJson = nlohmann::json;  // keys in sorted order, as programs have always been sent them
    HelloJson factors = HelloJson::array();
    for (std::size_t j = 0; j < spec.space.factors.size(); ++j) {
        const Factor& f = spec.space.factors[j];
        HelloJson factor = {{"name", f.name},
                            {"kind", to_string(f.kind)},
                            {"size", f.size},
                            {"stride", spec.space.strides[j]},
                            {"frozen", f.frozen}};
        if (f.kind == FactorKind::numeric) factor["lo"] = f.lo;
        if (!f.labels.empty()) factor["labels"] = f.labels;
        factors.push_back(std::move(factor));
    }
    HelloJson hello = {{"protocol", kName},  {"spec", spec.name},       {"states", spec.space.size},
                       {"factors", factors}, {"actions", spec.actions}, {"framings", {"binary", "json"}},
                       {"agent", nullptr}};
    if (agent && !spec.agents.empty()) hello["agent"] = {{"index", *agent}, {"name", spec.agents[*agent]}};
    // Labels the spec holds are UTF-8 (the spec reader checks); replace guards the rest.
    return hello.dump(-1, ' ', false, HelloJson::error_handler_t::replace) + "\n";
}

bool hello_complete(std::string_view reply) {
    return reply.find('\n') != std::string_view::npos || reply.size() > kMaxHelloLine;
}

Hello read_hello(std::string_view reply) {
    const Json j = json_line(reply, "handshake", kMaxHelloLine);
    if (!j.is_object() || !j.contains("protocol"))
        throw ProtocolError{"answered the handshake with " + shown(reply.substr(0, reply.find('\n'))) +
                            ", not {\"protocol\": \"" + kName + "\", ...}"};
    if (j["protocol"] != kName)
        throw ProtocolError{"speaks protocol " + shown_json(j["protocol"]) + ", rrcf speaks " + kName};
    Hello hello;
    const Json framing = j.value("framing", Json("binary"));
    const auto f = framing.is_string() ? from_name<Framing>(framing.get<std::string>()) : std::nullopt;
    if (!f) throw ProtocolError{"asked for framing " + shown_json(framing) + "; rrcf offers \"binary\" and \"json\""};
    hello.framing = *f;
    if (j.contains("name")) {
        if (!j["name"].is_string()) throw ProtocolError{"gave a name that is not a string"};
        hello.name = j["name"].get<std::string>();
        if (hello.name.size() > kMaxName)
            throw ProtocolError{"gave a name of " + std::to_string(hello.name.size()) + " bytes, more than " +
                                std::to_string(kMaxName)};
        if (utf8::printable(hello.name) != hello.name)  // C0, C1 (U+009B), DEL, bidi overrides, non-UTF-8
            throw ProtocolError{"gave a name with control characters: " + shown(std::string_view(hello.name))};
    }
    return hello;
}

void encode(Framing framing, const Space& space, std::uint32_t id, std::span<const StateIndex> states,
            std::string& out) {
    const std::size_t k = space.factors.size();
    out.clear();
    PositionRun run(space);
    if (framing == Framing::binary) {  // u32 id, u32 count, then count x factors u32 positions, little-endian
        out.resize(8 + states.size() * k * 4);
        char* at = out.data();
        write32(at, id);
        write32(at + 4, static_cast<std::uint32_t>(states.size()));
        at += 8;
        for (StateIndex s : states)
            for (const std::uint64_t p : run.of(s)) {
                write32(at, static_cast<std::uint32_t>(p));
                at += 4;
            }
        return;
    }
    out += "{\"id\":" + std::to_string(id) + ",\"states\":[";  // one line {"id":N,"states":[[p0,p1,...],...]}
    for (std::size_t i = 0; i < states.size(); ++i) {
        out += i ? ",[" : "[";
        const std::vector<std::uint64_t>& positions = run.of(states[i]);
        for (std::size_t j = 0; j < k; ++j) out += (j ? "," : "") + std::to_string(positions[j]);
        out += ']';
    }
    out += "]}\n";
}

bool complete(Framing framing, const Spec& spec, std::string_view reply, std::size_t n) {
    return framing == Framing::binary
               ? reply.size() >= 4 + 4 * n
               : reply.find('\n') != std::string_view::npos || reply.size() > answer_limit(spec, n);
}

void decode(Framing framing, const Spec& spec, std::string_view reply, std::uint32_t id,
            std::span<const StateIndex> states, std::span<ActionId> actions) {
    framing == Framing::binary ? decode_binary(spec, reply, id, states, actions)
                               : decode_json(spec, reply, id, states, actions);
}

const Factor* too_large_factor(const Space& space) {
    for (const Factor& f : space.factors)
        if (f.size > (std::uint64_t{1} << 32)) return &f;
    return nullptr;
}

}  // namespace rrcf::protocol
