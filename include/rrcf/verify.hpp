#pragma once
// rrcf verify: an independent check of every claim a report makes, against a
// policy, without re-running the search. It asks the policy about the listed
// states and their neighbours (O(|R| * factors) answers) and, where the report
// claims metric minimality, about the states nearer than rho.
//
// The claims, in the order they are checked (docs/reports.md says what each
// report field claims):
//   the seed takes the seed action; labels, distances and changes agree with the states;
//   every region state is valid, takes the seed action and is connected to the seed;
//   complete.region: no valid neighbour of the region outside it takes the seed action;
//   every boundary state is valid, adjacent to the region and takes its listed, other action;
//   complete.boundary: the boundary is every valid neighbour outside the region;
//   every minimal counterfactual is valid and takes its listed, other action;
//   complete.radius: no valid state nearer than rho takes another action (or, when an
//     invalid state nearer than rho was met, rho is the nearest boundary distance);
//   tied_minima: the minimal list is every state at rho taking another action;
//   proven_absent: no valid state (of the seed's slice) takes another action;
//   targets: each found distance is the nearest at which the target is taken, every
//     state at it is listed; proven_absent targets are taken nowhere.
#include <cstdint>
#include <string>
#include <vector>

#include "rrcf/policy.hpp"
#include "rrcf/policy_options.hpp"
#include "rrcf/report_reader.hpp"
#include "rrcf/spec.hpp"

namespace rrcf {

struct VerifyResult {
    bool holds = true;
    std::string false_claim;             // the first claim that does not hold, and why
    std::vector<std::string> checked;    // every claim found true, one line each
    std::vector<std::string> unchecked;  // claims the report lists too little to check, and why
    std::uint64_t policy_answers = 0;    // states asked (a state of a ball and a listed one may count twice)
};

// Throws rrcf::Error when the policy cannot answer; never throws for a false claim.
VerifyResult verify_report(const Spec& spec, Policy& policy, const StoredReport& report);

// The options a report's claims are checked under: with `backend` left to auto,
// the network runtime the report names (its setting "backend"; OpenCV DNN for a
// report written before rrcf chose runtimes), since another runtime's sums can
// move a margin in its last digits. Tables and programs ignore it.
PolicyOptions options_to_reproduce(const StoredReport& report, PolicyOptions options);

}  // namespace rrcf
