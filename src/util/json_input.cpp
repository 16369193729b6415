#include "util/json_input.hpp"

#include <unordered_set>
#include <vector>

namespace rrcf::json_input {

namespace {

using Json = nlohmann::ordered_json;

// Follows the parser's events: the depth, and the keys of each open object.
class Watch {
public:
    explicit Watch(int max_depth) : max_depth_(max_depth) {}

    bool operator()(int depth, Json::parse_event_t event, Json& parsed) {
        using E = Json::parse_event_t;
        switch (event) {
            case E::object_start:
            case E::array_start:
                if (depth >= max_depth_)
                    throw Refused(Refused::Kind::depth, "nested more than " + std::to_string(max_depth_) + " deep");
                open_.emplace_back();  // an array's set stays empty
                break;
            case E::object_end:
            case E::array_end:
                if (!open_.empty()) open_.pop_back();
                break;
            case E::key:
                if (!open_.empty() && !open_.back().insert(parsed.get<std::string>()).second)
                    throw Refused(Refused::Kind::duplicate_key,
                                  "key '" + parsed.get<std::string>() + "' twice in one object");
                break;
            case E::value: break;
        }
        return true;
    }

private:
    int max_depth_;
    std::vector<std::unordered_set<std::string>> open_;
};

}  // namespace

Json parse(std::string_view text, int max_depth) {
    try {
        return Json::parse(text.begin(), text.end(), Watch(max_depth));
    } catch (const Json::exception&) {  // syntax errors, truncation, numbers out of range
        throw Refused(Refused::Kind::syntax, "not valid JSON (truncated or damaged)");
    }
}

}  // namespace rrcf::json_input
