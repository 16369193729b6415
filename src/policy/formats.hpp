#pragma once
// The format table (private to src/): one row per policy file format.
#include <memory>
#include <span>
#include <string>

#include "rrcf/network.hpp"
#include "rrcf/policy_file.hpp"

namespace rrcf {

struct PolicyFormatInfo {
    const char* name;        // --policy-format and the report's policy.format
    const char* extensions;  // space-separated, without the leading dot; the longest matching suffix wins
    std::unique_ptr<Policy> (*load)(const Spec& spec, const std::string& path, const PolicyOptions& options);
    // Networks and programs: the answers are computed per call, so they sit
    // behind a cache (one evaluation per state), are asked in batches and may be
    // materialized; describe() says what rrcf check shows of a network.
    bool computed = false;
    NetworkSummary (*describe)(const Spec& spec, const std::string& path, const PolicyOptions& options) = nullptr;
    // Markov games: whether one file can hold several agents' decisions (--agent picks one).
    bool agents = false;
    // The report's sha256 of the policy, when more than the file's bytes: a program's command and the files it names.
    std::string (*identity)(const std::string& path) = nullptr;
};

std::span<const PolicyFormatInfo> policy_formats();
// nullptr when no row has that name.
const PolicyFormatInfo* policy_format_named(const std::string& name);

}  // namespace rrcf
