#include <catch2/catch.hpp>

#include <cstring>
#include <filesystem>
#include <vector>

#include "helpers.hpp"
#include "policy/process_protocol.hpp"
#include "policy/word_mask.hpp"
#include "rrcf/error.hpp"
#include "rrcf/policy_file.hpp"

using namespace rrcf;
using namespace rrcf::test;

namespace {

// A .npy file in memory: header padded to 64 bytes as numpy writes it.
std::string npy(const std::string& descr, const std::string& shape, const std::string& data, int version = 1,
                const std::string& fortran = "False") {
    std::string header = "{'descr': '" + descr + "', 'fortran_order': " + fortran + ", 'shape': " + shape + ", }";
    const std::size_t pre = version == 1 ? 10 : 12;
    while ((pre + header.size() + 1) % 64) header += ' ';
    header += '\n';
    std::string out = "\x93NUMPY";
    out += static_cast<char>(version);
    out += '\0';
    const std::size_t n = header.size();
    out += static_cast<char>(n & 0xff);
    out += static_cast<char>((n >> 8) & 0xff);
    if (version != 1) {
        out += static_cast<char>((n >> 16) & 0xff);
        out += static_cast<char>((n >> 24) & 0xff);
    }
    return out + header + data;
}

template <class T>
std::string raw(const std::vector<T>& values, bool big_endian = false) {
    std::string out(values.size() * sizeof(T), '\0');
    std::memcpy(out.data(), values.data(), out.size());
    if (big_endian)
        for (std::size_t i = 0; i < values.size(); ++i)
            std::reverse(out.begin() + static_cast<long>(i * sizeof(T)),
                         out.begin() + static_cast<long>((i + 1) * sizeof(T)));
    return out;
}

Spec small_spec() {
    return parse_spec(
        "name: small\nfactors:\n  - {name: a, kind: numeric, range: [0, 2]}\n"
        "  - {name: c, kind: categorical, values: [u, v]}\nactions: [L, R, S]\n",
        "small.yaml");
}

std::vector<ActionId> all_actions(const Spec& spec, const std::string& path, const std::string& format = {}) {
    const auto policy = load_policy(spec, identify_policy_file(path, format));
    std::vector<StateIndex> states(spec.space.size);
    for (StateIndex s = 0; s < states.size(); ++s) states[s] = s;
    std::vector<ActionId> actions(states.size());
    policy->act(states, actions);
    return actions;
}

std::string load_error(const Spec& spec, const std::string& path, const std::string& format = {}) {
    try {
        all_actions(spec, path, format);
    } catch (const Error& e) {
        return e.one_line();
    }
    return "no error";
}

const std::vector<ActionId> kExpected{0, 1, 2, 0, 1, 2};

}  // namespace

TEST_CASE("CSV tables: labels or integers, any column order", "[policy]") {
    const Spec spec = small_spec();
    CHECK(all_actions(spec, write_temp("p.csv", "a,c,action\n0,u,L\n0,v,R\n1,u,S\n1,v,0\n2,0,1\n2,1,S\n")) ==
          kExpected);
    CHECK(all_actions(spec, write_temp("p.csv",
                                       "action, c ,a\r\nL,u,0\r\nR,v,0\r\nS,u,1\r\nL,v,1\r\nR,u,2\r\n\"S\",v,2\r\n")) ==
          kExpected);
}

TEST_CASE("CSV table errors", "[policy]") {
    const Spec spec = small_spec();
    CHECK(load_error(spec, write_temp("p.csv", "a,action\n0,L\n")).find(":1: missing column 'c'") != std::string::npos);
    CHECK(load_error(spec, write_temp("p.csv", "a,c,b,action\n")).find(":1: unknown column 'b'") != std::string::npos);
    CHECK(
        load_error(spec, write_temp("p.csv", "a,c,action\n0,u,L\n0,u,R\n")).find(":3: state (a=0,c=u) appears twice") !=
        std::string::npos);
    CHECK(load_error(spec, write_temp("p.csv", "a,c,action\n0,u,JUMP\n")).find(":2: unknown action 'JUMP'") !=
          std::string::npos);
    CHECK(load_error(spec, write_temp("p.csv", "a,c,action\n0,u,1.5\n")).find("unknown action '1.5'") !=
          std::string::npos);
    CHECK(load_error(spec, write_temp("p.csv", "a,c,action\n0,u,3\n")).find("unknown action '3'") != std::string::npos);
    CHECK(load_error(spec, write_temp("p.csv", "a,c,action\n7,u,1\n")).find(":2: value 7 is out of domain") !=
          std::string::npos);
    CHECK(load_error(spec, write_temp("p.csv", "a,c,action\n0,u\n")).find(":2: row has 2 cells") != std::string::npos);
    CHECK(load_error(spec, write_temp("p.csv", "")).find("empty") != std::string::npos);
    CHECK(load_error(spec, write_temp("p.csv", "a,c,action\n")).find("no rows") != std::string::npos);
    // A state the table lacks is an error when asked for, naming the state.
    CHECK(load_error(spec, write_temp("p.csv", "a,c,action\n0,u,L\n"))
              .find("state (a=0,c=v) (index 1) is not in the table") != std::string::npos);
}

TEST_CASE("YAML and JSON index maps", "[policy]") {
    const Spec spec = small_spec();
    CHECK(all_actions(spec, write_temp("p.yaml", "0: 0\n1: 1\n2: 2\n3: 0\n4: 1\n5: 2\n")) == kExpected);
    CHECK(all_actions(spec, write_temp("p.json", R"({"0": 0, "1": 1, "2": 2, "3": "L", "4": 1, "5": 2})")) ==
          kExpected);
    CHECK(all_actions(spec, write_temp("p.txt", "{0: 0, 1: 1, 2: 2, 3: 0, 4: 1, 5: 2}"), "yaml") == kExpected);
    CHECK(load_error(spec, write_temp("p.yaml", "0: 0\nx: 1\n")).find(":2: a state index key must be an integer") !=
          std::string::npos);
    CHECK(load_error(spec, write_temp("p.yaml", "0: 0\n6: 1\n")).find("state index 6 is outside the space") !=
          std::string::npos);
    CHECK(load_error(spec, write_temp("p.yaml", "0: 0\n0: 1\n")).find(":2: key '0' twice in one mapping") !=
          std::string::npos);  // the YAML reader's own check, before the table's
    CHECK(load_error(spec, write_temp("p.yaml", "0: 0\n+0: 1\n")).find("appears twice") != std::string::npos);
    CHECK(load_error(spec, write_temp("p.yaml", "0: 9\n")).find("unknown action '9'") != std::string::npos);
    CHECK(load_error(spec, write_temp("p.yaml", "[1, 2]\n")).find("expected a mapping") != std::string::npos);
    CHECK(load_error(spec, write_temp("p.json", "{\"0\": 1,")).find("YAML syntax error") != std::string::npos);
    CHECK(load_error(spec, write_temp("p.yaml", "0: 0\n")).find("(index 1) is not in the table") != std::string::npos);
}

TEST_CASE("NPY tables: every integer dtype, versions, k-D shape, big endian", "[policy]") {
    const Spec spec = small_spec();
    const std::vector<std::int64_t> v64{0, 1, 2, 0, 1, 2};
    CHECK(all_actions(spec, write_temp("p.npy", npy("<i8", "(6,)", raw(v64)))) == kExpected);
    CHECK(all_actions(spec, write_temp("p.npy", npy("<i8", "(3, 2)", raw(v64), 2))) == kExpected);
    CHECK(all_actions(spec, write_temp("p.npy", npy(">i8", "(6,)", raw(v64, true), 3))) == kExpected);
    CHECK(all_actions(spec, write_temp("p.npy", npy("|u1", "(6,)",
                                                    raw(std::vector<std::uint8_t>{0, 1, 2, 0, 1, 2})))) == kExpected);
    CHECK(all_actions(spec, write_temp("p.npy", npy("|i1", "(6,)", raw(std::vector<std::int8_t>{0, 1, 2, 0, 1, 2})))) ==
          kExpected);
    CHECK(all_actions(spec, write_temp("p.npy", npy("<i2", "(6,)",
                                                    raw(std::vector<std::int16_t>{0, 1, 2, 0, 1, 2})))) == kExpected);
    CHECK(all_actions(spec, write_temp("p.npy", npy("<u2", "(6,)",
                                                    raw(std::vector<std::uint16_t>{0, 1, 2, 0, 1, 2})))) == kExpected);
    CHECK(all_actions(spec, write_temp("p.npy", npy("<i4", "(6,)",
                                                    raw(std::vector<std::int32_t>{0, 1, 2, 0, 1, 2})))) == kExpected);
    CHECK(all_actions(spec, write_temp("p.npy", npy("<u4", "(6,)",
                                                    raw(std::vector<std::uint32_t>{0, 1, 2, 0, 1, 2})))) == kExpected);
    CHECK(all_actions(spec, write_temp("p.npy", npy("<u8", "(6,)",
                                                    raw(std::vector<std::uint64_t>{0, 1, 2, 0, 1, 2})))) == kExpected);
}

TEST_CASE("NPY errors", "[policy]") {
    const Spec spec = small_spec();
    const std::string data = raw(std::vector<std::int64_t>{0, 1, 2, 0, 1, 2});
    CHECK(load_error(spec, write_temp("p.npy", npy("<f8", "(6,)", data))).find("'<f8' is not an integer type") !=
          std::string::npos);
    CHECK(load_error(spec, write_temp("p.npy", npy("<i8", "(5,)", data))).find("shape (5,) does not match") !=
          std::string::npos);
    CHECK(load_error(spec, write_temp("p.npy", npy("<i8", "(2, 3)", data))).find("expected (6,) or (3, 2)") !=
          std::string::npos);
    CHECK(load_error(spec, write_temp("p.npy", npy("<i8", "(6,)", data.substr(0, 40))))
              .find("truncated data: 40 bytes, expected 6 entries of 8 bytes") != std::string::npos);
    CHECK(load_error(spec, write_temp("p.npy", npy("<i8", "(6,)", data, 1, "True"))).find("Fortran order") !=
          std::string::npos);
    CHECK(load_error(spec, write_temp("p.npy", "PK\x03\x04 not numpy")).find("bad magic") != std::string::npos);
    CHECK(load_error(spec, write_temp("p.npy", npy("<i8", "(6,)", data).substr(0, 30))).find("truncated .npy header") !=
          std::string::npos);
    CHECK(load_error(spec, write_temp("p.npy", npy("<i8", "(6,)", raw(std::vector<std::int64_t>{0, 1, 2, 3, 1, 2}))))
              .find("state (a=1,c=v) has action 3, outside the 3 declared actions") != std::string::npos);
    CHECK(load_error(spec, write_temp("p.npy", npy("<i8", "(6,)", raw(std::vector<std::int64_t>{0, -1, 2, 0, 1, 2}))))
              .find("has action -1") != std::string::npos);
}

TEST_CASE("policy formats come from the extension or the override", "[policy]") {
    const std::string csv = write_temp("p.csv", "a,c,action\n");
    CHECK(identify_policy_file(csv).format == "csv");
    CHECK(identify_policy_file(csv, "yaml").format == "yaml");
    CHECK(identify_policy_file(write_temp("p.YML", "")).format == "yaml");
    CHECK_THROWS_WITH(identify_policy_file(write_temp("p.pkl", "")), Catch::Contains("unknown policy format 'pkl'"));
    CHECK_THROWS_WITH(identify_policy_file("/nonexistent.csv"), Catch::Contains("no such file"));
    // sha256 of "a,c,action\n" (sha256sum), and of a file larger than the 1 MiB read buffer
    CHECK(identify_policy_file(csv).sha256 == "bec038b0abd86515148972f2eb461170a18d486fde7706c313f47922cbc8f882");
    CHECK(identify_policy_file(write_temp("big.csv", std::string(3 << 20, 'a'))).sha256 ==
          "6f850bc94ae6f7de14297c01616c36d712d22864497b28a63b81d776b035e656");
}

TEST_CASE("tables of spaces over 2^26 states are hashed and still find duplicates and missing states", "[policy]") {
    const Spec big = parse_spec(
        "name: big\nfactors:\n  - {name: x, kind: numeric, range: [0, 134217727]}\n"
        "  - {name: c, kind: categorical, values: [u, v]}\nactions: [L, R, S]\n",
        "big.yaml");
    REQUIRE(big.space.size == (StateIndex{1} << 28));  // above the dense limit of 2^26
    auto ask = [&](const std::string& path, std::vector<StateIndex> states) {
        const auto policy = load_policy(big, identify_policy_file(path));
        std::vector<ActionId> actions(states.size());
        policy->act(states, actions);
        return actions;
    };
    const std::string csv = write_temp("big.csv", "x,c,action\n5,u,R\n5,v,S\n134217727,v,L\n");
    CHECK(ask(csv, {10, 11, (StateIndex{1} << 28) - 1}) == std::vector<ActionId>{1, 2, 0});
    CHECK_THROWS_WITH(ask(csv, {12}), Catch::Contains("state (x=6,c=u) (index 12) is not in the table"));
    CHECK(load_error(big, write_temp("dup.csv", "x,c,action\n5,u,R\n6,u,R\n5,u,S\n"))
              .find("dup.csv:4: state (x=5,c=u) appears twice (first at line 2") != std::string::npos);
    const std::string map = write_temp("big.yaml", "10: 1\n268435455: 2\n");
    CHECK(ask(map, {268435455, 10}) == std::vector<ActionId>{2, 1});
    CHECK(load_error(big, write_temp("dup.yaml", "10: 1\n11: 0\n+10: 2\n")).find("appears twice") != std::string::npos);
}

TEST_CASE("the longest extension names the format, and exec: is a program", "[policy]") {
    const std::string dir = temp_dir();
    for (const auto& [name, format] : std::vector<std::pair<std::string, std::string>>{{"a.exec.yaml", "exec"},
                                                                                       {"b.EXEC.YML", "exec"},
                                                                                       {"c.yaml", "yaml"},
                                                                                       {"d.exec.json", "json"},
                                                                                       {"e.onnx", "onnx"},
                                                                                       {"f.csv", "csv"}}) {
        // An .exec.yaml is read for its identity (the program it names): a real one.
        const std::string path = write_temp(name, format == "exec" ? "command: ['true']\n" : "x");
        CHECK(identify_policy_file(path).format == format);
    }
    const PolicyFile p = identify_policy_file("exec:python3 serve.py");
    CHECK(p.format == "exec");
    CHECK(p.path == "exec:python3 serve.py");
    CHECK(p.sha256.size() == 64);
    CHECK(identify_policy_file("exec:python3 other.py").sha256 != p.sha256);
    CHECK_THROWS_AS(identify_policy_file("exec:x", "csv"), Error);
    (void)dir;
}

TEST_CASE("the agent is named, numbered, or required", "[policy][agents]") {
    Spec game = parse_spec(
        "name: g\nfactors: [{name: x, kind: numeric, range: [0, 1]}]\nactions: [l, r]\nagents: [cat, dog]\n", "g");
    CHECK(agent_index(game, "cat") == 0u);
    CHECK(agent_index(game, "dog") == 1u);
    CHECK(agent_index(game, "1") == 1u);
    CHECK_THROWS_WITH(agent_index(game, ""), Catch::Contains("say whose decision"));
    CHECK_THROWS_WITH(agent_index(game, "2"), Catch::Contains("unknown agent '2'"));
    CHECK_THROWS_WITH(agent_index(game, "cow"), Catch::Contains("unknown agent 'cow'"));
    const Spec one = parse_spec(
        "name: o\nfactors: [{name: x, kind: numeric, range: [0, 1]}]\nactions: [l, r]\n"
        "agents: [solo]\n",
        "o");
    CHECK(agent_index(one, "") == 0u);
    const Spec none = parse_spec("name: n\nfactors: [{name: x, kind: numeric, range: [0, 1]}]\nactions: [l, r]\n", "n");
    CHECK(agent_index(none, "") == std::nullopt);
    CHECK_THROWS_WITH(agent_index(none, "0"), Catch::Contains("declares no agents"));
    CHECK_THROWS_WITH(parse_spec("name: b\nfactors: [{name: x, kind: numeric, range: [0, 1]}]\nactions: [l]\n"
                                 "agents: [a, 'b c']\n",
                                 "b"),
                      Catch::Contains("holds a space"));
}

TEST_CASE("a CSV table carries one action column per agent", "[policy][agents]") {
    const Spec game = parse_spec(
        "name: g\nfactors: [{name: x, kind: numeric, range: [0, 1]}]\nactions: [l, r]\nagents: [cat, dog]\n", "g");
    const std::string table = write_temp("game.csv", "action.dog,x,action.cat\nr,0,l\nl,1,l\n");
    const PolicyFile file = identify_policy_file(table);
    std::vector<StateIndex> states = {0, 1};
    std::vector<ActionId> actions(2);
    PolicyOptions o;
    o.agent = "cat";
    load_policy(game, file, o)->act(states, actions);
    CHECK(actions == std::vector<ActionId>{0, 0});
    o.agent = "dog";
    load_policy(game, file, o)->act(states, actions);
    CHECK(actions == std::vector<ActionId>{1, 0});
    o.agent = "";
    CHECK_THROWS_WITH(load_policy(game, file, o), Catch::Contains("say whose decision"));
}

TEST_CASE("a request holds each state's positions, in runs of consecutive states and out of order alike", "[protocol]") {
    const Spec spec = parse_spec(
        "name: p\nfactors:\n  - {name: a, kind: numeric, range: [0, 2]}\n  - {name: b, kind: categorical, values: [x, y]}\n"
        "  - {name: c, kind: cyclic, size: 5}\nactions: [u, v]\n",
        "p.yaml");
    // every state in order (the carries), then jumps, repeats and the way back
    std::vector<StateIndex> states;
    for (StateIndex s = 0; s < spec.space.size; ++s) states.push_back(s);
    for (StateIndex s : {29, 0, 0, 1, 7, 6, 7, 8, 14, 15, 3}) states.push_back(s);
    std::string binary, json;
    protocol::encode(protocol::Framing::binary, spec.space, 9, states, binary);
    protocol::encode(protocol::Framing::json, spec.space, 9, states, json);
    REQUIRE(binary.size() == 8 + states.size() * 3 * 4);
    std::string want_json = "{\"id\":9,\"states\":[";
    for (std::size_t i = 0; i < states.size(); ++i) {
        want_json += i ? ",[" : "[";
        for (std::size_t j = 0; j < 3; ++j) {
            std::uint32_t got;
            std::memcpy(&got, binary.data() + 8 + (i * 3 + j) * 4, 4);  // little-endian on this machine
            CHECK(got == position(spec.space, states[i], j));
            want_json += (j ? "," : "") + std::to_string(position(spec.space, states[i], j));
        }
        want_json += "]";
    }
    CHECK(json == want_json + "]}\n");
}

TEST_CASE("a table's words of 64 states name the states act() answers an action for", "[words]") {
    // 130 states: two full words and a word of 2, read past by none
    const Spec spec = parse_spec("name: w\nfactors:\n  - {name: a, kind: numeric, range: [0, 129]}\nactions: [p, q, r]\n",
                                 "w.yaml");
    std::vector<std::uint8_t> u8(130);
    std::vector<std::int8_t> i8(130);
    std::string csv = "a,action\n";
    for (std::size_t s = 0; s < 130; ++s) {
        u8[s] = static_cast<std::uint8_t>((s * 7 + s / 9) % 3);
        i8[s] = static_cast<std::int8_t>(u8[s]);
        csv += std::to_string(s) + "," + "pqr"[u8[s]] + "\n";
    }
    const std::string data = std::string(reinterpret_cast<const char*>(u8.data()), 130);
    for (const std::string& path : {write_temp("w.npy", npy("|u1", "(130,)", data)),
                                    write_temp("w8.npy", npy("|i1", "(130,)", raw(i8))), write_temp("w.csv", csv)}) {
        INFO(path);
        const auto policy = load_policy(spec, identify_policy_file(path));
        for (std::uint64_t word = 0; word < 3; ++word)
            for (ActionId a = 0; a < 4; ++a) {  // 3: no state takes it
                std::uint64_t mask = ~std::uint64_t{0};
                REQUIRE(policy->action_word(word, a, mask));
                for (unsigned bit = 0; bit < 64; ++bit) {
                    const StateIndex s = word * 64 + bit;
                    CHECK(((mask >> bit) & 1) == (s < 130 && u8[s] == a));
                }
            }
        std::uint64_t mask = 0;
        CHECK_FALSE(policy->action_word(3, 0, mask));  // past the space
    }
    CHECK(equal_mask(u8.data(), 64, 300) == 0);  // an action no byte can hold
}
