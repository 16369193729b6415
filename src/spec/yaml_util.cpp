#include "spec/yaml_util.hpp"

#include <algorithm>
#include <charconv>
#include <map>

#include "util/utf8.hpp"

namespace rrcf::yaml {

int line_of(const YAML::Node& node) {
    const YAML::Mark m = node.Mark();
    return m.line >= 0 ? m.line + 1 : 0;
}

namespace {

// Refuses a mapping that names a key twice (yaml-cpp keeps both and finds the
// first; PyYAML and most other readers take the last), in the whole document.
// Aliases make the tree a graph that can be exponentially larger than the
// text, so the walk is bounded too.
class DuplicateKeys {
public:
    explicit DuplicateKeys(const std::string& source) : source_(source) {}

    void walk(const YAML::Node& node) {
        if (++visited_ > kMaxVisits)
            throw Error(source_, line_of(node), "too large once its aliases (*name) are expanded",
                        "write the values out instead of repeating aliases of aliases");
        if (node.IsSequence()) {
            for (const YAML::Node& item : node) walk(item);
        } else if (node.IsMap()) {
            std::map<std::string, int> first_line;
            for (const auto& kv : node) {
                if (kv.first.IsScalar()) {
                    const auto [it, fresh] = first_line.emplace(kv.first.Scalar(), line_of(kv.first));
                    if (!fresh)
                        throw Error(source_, line_of(kv.first),
                                    "key '" + kv.first.Scalar() + "' twice in one mapping (first on line " +
                                        std::to_string(it->second) + ")",
                                    "keep one of them: other readers take the other");
                }
                walk(kv.second);
            }
        }
    }

private:
    static constexpr std::uint64_t kMaxVisits = 50'000'000;
    const std::string& source_;
    std::uint64_t visited_ = 0;
};

}  // namespace

YAML::Node parse(const std::string& text, const std::string& source) {
    // YAML is UTF-8 here (reports, pictures and policy programs get these strings).
    if (const std::size_t bad = utf8::first_invalid(text); bad != text.size()) {
        const int line =
            1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(bad), '\n'));
        throw Error(source, line, "byte " + std::to_string(bad) + " is not valid UTF-8", "save the file as UTF-8");
    }
    try {
        YAML::Node root = YAML::Load(text);
        DuplicateKeys(source).walk(root);
        return root;
    } catch (const YAML::Exception& e) {
        const int line = e.mark.line >= 0 ? e.mark.line + 1 : 0;
        throw Error(source, line, "YAML syntax error: " + e.msg, "check indentation, colons and brackets");
    }
}

bool parse_int(std::string_view text, std::int64_t& out) {
    if (text.empty()) return false;
    const char* first = text.data();
    if (*first == '+') ++first;
    const char* last = text.data() + text.size();
    auto [ptr, ec] = std::from_chars(first, last, out);
    return ec == std::errc() && ptr == last;
}

void Reader::fail(const YAML::Node& at, const std::string& what, const std::string& hint) const {
    throw Error(source, line_of(at), what, hint);
}

void Reader::only_keys(const YAML::Node& map, std::initializer_list<const char*> allowed,
                       const std::string& where) const {
    for (const auto& kv : map) {
        const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : std::string("?");
        bool ok = false;
        std::string list;
        std::vector<std::string> names;
        for (const char* a : allowed) {
            ok = ok || key == a;
            list += list.empty() ? a : std::string(", ") + a;
            names.emplace_back(a);
        }
        if (!ok) fail(kv.first, "unknown key '" + key + "' in " + where, did_you_mean(key, names) + "allowed: " + list);
    }
}

const YAML::Node& Reader::require_map(const YAML::Node& node, const std::string& what) const {
    if (!node.IsMap()) fail(node, what + " must be a mapping");
    return node;
}

const YAML::Node& Reader::require_sequence(const YAML::Node& node, const std::string& what) const {
    if (!node.IsSequence()) fail(node, what + " must be a list");
    return node;
}

std::string Reader::string(const YAML::Node& node, const std::string& what) const {
    if (!node.IsScalar() || node.Scalar().empty()) fail(node, what + " must be a non-empty string");
    return node.Scalar();
}

std::int64_t Reader::integer(const YAML::Node& node, const std::string& what) const {
    std::int64_t v = 0;
    if (!node.IsScalar() || !parse_int(node.Scalar(), v)) fail(node, what + " must be an integer");
    return v;
}

std::uint64_t Reader::positive(const YAML::Node& node, const std::string& what) const {
    const std::int64_t v = integer(node, what);
    if (v <= 0) fail(node, what + " must be a positive integer", "got " + std::to_string(v));
    return static_cast<std::uint64_t>(v);
}

bool Reader::boolean(const YAML::Node& node, const std::string& what) const {
    if (node.IsScalar()) {
        const std::string& s = node.Scalar();
        if (s == "true" || s == "True") return true;
        if (s == "false" || s == "False") return false;
    }
    fail(node, what + " must be true or false");
}

}  // namespace rrcf::yaml
