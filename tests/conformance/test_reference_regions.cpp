#include <yaml-cpp/yaml.h>
#include <catch2/catch.hpp>

#include <set>

#include "conformance.hpp"
#include "rrcf/policy_file.hpp"
#include "rrcf/search.hpp"
#include "rrcf/spec.hpp"
#include "rrcf/state.hpp"

using namespace rrcf;

namespace {

StateIndex tuple_index(const Space& sp, const YAML::Node& t) {
    Positions p;
    for (const YAML::Node& v : t) p.push_back(v.as<std::uint64_t>());
    return state_index(sp, p);
}

}  // namespace

TEST_CASE("regions, counts and counterfactuals equal the reference implementation's", "[conformance]") {
    const Spec spec = load_spec(std::string(RRCF_SOURCE_DIR) + "/configs/taxi-v3.yaml");
    for (const std::string model : {"dqn-0", "dqn-100"}) {
        const auto policy =
            load_policy(spec, identify_policy_file(test::reference_dir() + "/" + model + ".state_action_mapping.yaml"));
        for (const std::string seed : {"0_0_0_2", "0_1_2_1", "1_1_1_2"}) {
            INFO(model << " seed " << seed);
            const YAML::Node ref = YAML::LoadFile(test::reference_dir() + "/regions/" + model + "/" + seed + ".yaml");
            const StateIndex s0 = tuple_index(spec.space, ref["metadata"]["seed_tuple"]);
            const Explanation ex = explain(spec.space, *policy, s0, {});

            CHECK(ex.seed_action == ref["metadata"]["initial_action"].as<int>());
            CHECK(ex.region.size() == ref["metadata"]["region_size"].as<std::size_t>());
            CHECK(ex.stats.visited == ref["metadata"]["visited"].as<std::uint64_t>());
            CHECK(ex.stats.opened == ref["metadata"]["opened"].as<std::uint64_t>());

            std::set<StateIndex> region;
            for (const YAML::Node& t : ref["rr_tuples"]) region.insert(tuple_index(spec.space, t));
            const auto ours_region = ex.region.to_vector();
            CHECK(std::set<StateIndex>(ours_region.begin(), ours_region.end()) == region);

            std::set<std::pair<StateIndex, int>> cfs, ours;
            for (const YAML::Node& c : ref["counterfactuals_found"])
                cfs.insert({tuple_index(spec.space, c["state"]), c["action"].as<int>()});
            for (const Counterfactual& c : ex.boundary) ours.insert({c.state, c.action});
            CHECK(ours == cfs);

            // The reference's depth of a minimal counterfactual is its hybrid distance.
            Distance min_depth = ~Distance{0};
            for (const YAML::Node& c : ref["counterfactuals_found"])
                min_depth = std::min(min_depth, c["depth"].as<Distance>());
            CHECK(ex.rho == min_depth);
        }
    }
}
