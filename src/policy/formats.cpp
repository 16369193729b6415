// The format table. To add a policy format: write its loader in its own file,
// declare it below, add its row, and list the file in src/CMakeLists.txt.
#include "policy/formats.hpp"

#include "policy/onnx_backend.hpp"

namespace rrcf {

std::unique_ptr<Policy> load_csv_policy(const Spec& spec, const std::string& path,
                                        const PolicyOptions&);  // csv_policy.cpp
std::unique_ptr<Policy> load_index_map_policy(const Spec& spec, const std::string& path,
                                              const PolicyOptions&);  // index_map_policy.cpp
std::unique_ptr<Policy> load_npy_policy(const Spec& spec, const std::string& path,
                                        const PolicyOptions&);  // npy_policy.cpp
std::unique_ptr<Policy> load_process_policy(const Spec& spec, const std::string& path,
                                            const PolicyOptions& options);  // process_policy.cpp
std::string process_policy_identity(const std::string& path);               // process_policy.cpp

namespace {

// Through the backend's table: the binary loads OpenCV only here (policy/onnx_backend.hpp).
std::unique_ptr<Policy> load_network(const Spec& spec, const std::string& path, const PolicyOptions& options) {
    return onnx_backend().load(spec, path, options);
}
NetworkSummary describe_network(const Spec& spec, const std::string& path, const PolicyOptions& options) {
    return onnx_backend().describe(spec, path, options);
}

const PolicyFormatInfo kFormats[] = {
    {"csv", "csv", load_csv_policy, false, nullptr, true},
    {"yaml", "yaml yml", load_index_map_policy},
    {"json", "json", load_index_map_policy},
    {"npy", "npy", load_npy_policy},
    {"onnx", "onnx", load_network, true, describe_network, true},
    // A program (exec:CMD, or a file naming its command): answers cached like a network's.
    {"exec", "exec.yaml exec.yml", load_process_policy, true, nullptr, true, process_policy_identity},
};

}  // namespace

std::span<const PolicyFormatInfo> policy_formats() { return kFormats; }

const PolicyFormatInfo* policy_format_named(const std::string& name) {
    for (const PolicyFormatInfo& f : kFormats)
        if (name == f.name) return &f;
    return nullptr;
}

}  // namespace rrcf
