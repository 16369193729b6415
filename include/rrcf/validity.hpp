#pragma once
// Which states exist. A spec may declare constraints (boolean expressions over
// factor names and labels) and forbidden partial assignments; every other
// combination of factor values is a valid state. The search never asks the
// policy about an invalid state, never counts it and never reports it.
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "rrcf/space.hpp"
#include "rrcf/state_filter.hpp"

namespace rrcf {

struct Constraint {
    std::string expression;  // muParser syntax: P != D || P == InTaxi
    int line = 0;            // in the spec, for errors
};

struct ForbiddenAssignment {
    std::vector<std::pair<std::size_t, std::uint64_t>> positions;  // (factor, position): all must hold
    std::string text;                                              // as written, e.g. {x: 2, y: 1}
    int line = 0;
};

struct Validity {
    std::vector<Constraint> constraints;
    std::vector<ForbiddenAssignment> forbid;
    bool everything_valid() const { return constraints.empty() && forbid.empty(); }
};

// In expressions a numeric factor is its value, a categorical or cyclic one its
// position, and every label (an identifier with the same position wherever it
// appears) the constant position. Throws rrcf::Error(source, line) for a syntax
// error, an unknown name, an ambiguous label or an assignment.
void check_constraints(const Space& space, const Validity& validity, const std::string& source);

// nullptr when every state is valid.
std::unique_ptr<StateFilter> make_state_filter(const Space& space, const Validity& validity);

// Why s is invalid, for a person: "violates 'P != D || P == InTaxi' (line 12)"; nullopt when valid.
std::optional<std::string> invalid_reason(const Space& space, const Validity& validity, StateIndex s);

}  // namespace rrcf
