#pragma once
// Tabular policies (private to src/).
#include <memory>
#include <string>

#include "rrcf/policy.hpp"
#include "rrcf/spec.hpp"

namespace rrcf {

std::unique_ptr<Policy> load_csv_policy(const Spec& spec, const std::string& path);
std::unique_ptr<Policy> load_index_map_policy(const Spec& spec, const std::string& path);  // YAML or JSON
std::unique_ptr<Policy> load_npy_policy(const Spec& spec, const std::string& path);

}  // namespace rrcf
