// Constraints are evaluated with muParser (libmuparser-dev). A mu::Parser keeps
// pointers to its variables and is not safe to share, so each thread gets its
// own evaluator: one parser per constraint over one array of factor values.
#include "rrcf/validity.hpp"

#include <muParser.h>
#include <tbb/enumerable_thread_specific.h>

#include <map>
#include <stdexcept>

#include "rrcf/error.hpp"
#include "spec/identifier.hpp"

namespace rrcf {

namespace {

// Whether muParser takes the name (it limits length and reserves some names).
bool muparser_accepts(const std::string& name) {
    try {
        mu::Parser p;
        p.DefineConst(name, 0);
        return true;
    } catch (const mu::Parser::exception_type&) {
        return false;
    }
}

// Labels usable as constants: identifiers muParser takes, not factor names, with one position
// wherever they appear (nullopt: ambiguous, so not defined).
using Labels = std::map<std::string, std::optional<std::uint64_t>>;

Labels label_constants(const Space& space) {
    Labels labels;
    for (const Factor& f : space.factors)
        for (std::uint64_t p = 0; p < f.labels.size(); ++p) {
            if (!is_identifier(f.labels[p]) || !muparser_accepts(f.labels[p])) continue;
            auto [it, fresh] = labels.emplace(f.labels[p], p);
            if (!fresh && it->second != p) it->second = std::nullopt;
        }
    for (const Factor& f : space.factors) labels.erase(f.name);
    return labels;
}

double logical_not(double v) { return v == 0 ? 1 : 0; }

// Gives a parser the names of a spec: `!`, each factor as a variable in `values`,
// each usable label as a constant. Throws std::invalid_argument for a factor
// name muParser refuses.
void define_names(mu::Parser& p, const Space& space, const Labels& labels, std::vector<double>& values) {
    p.DefineInfixOprt("!", logical_not);
    for (std::size_t j = 0; j < space.factors.size(); ++j) try {
            p.DefineVar(space.factors[j].name, &values[j]);
        } catch (const mu::Parser::exception_type& err) {
            throw std::invalid_argument("factor name '" + space.factors[j].name +
                                        "' cannot be used in constraints: " + err.GetMsg());
        }
    for (const auto& [label, position] : labels)
        if (position) p.DefineConst(label, static_cast<double>(*position));
}

class Evaluator {
public:
    Evaluator(const Space& space, const Validity& validity, const Labels& labels)
        : values_(space.factors.size()), parsers_(validity.constraints.size()) {
        for (std::size_t c = 0; c < parsers_.size(); ++c) {
            define_names(parsers_[c], space, labels, values_);
            parsers_[c].SetExpr(validity.constraints[c].expression);
        }
    }
    // Index of the first constraint s violates, or -1.
    int violated(const Space& space, StateIndex s) {
        for (std::size_t j = 0; j < values_.size(); ++j) {
            const Factor& f = space.factors[j];
            const std::uint64_t p = position(space, s, j);
            values_[j] = f.kind == FactorKind::numeric ? static_cast<double>(f.lo + static_cast<std::int64_t>(p))
                                                       : static_cast<double>(p);
        }
        for (std::size_t c = 0; c < parsers_.size(); ++c)
            if (parsers_[c].Eval() == 0) return static_cast<int>(c);
        return -1;
    }

private:
    std::vector<double> values_;
    std::vector<mu::Parser> parsers_;
};

int forbidden_by(const Space& space, const Validity& validity, StateIndex s) {
    for (std::size_t k = 0; k < validity.forbid.size(); ++k) {
        bool all = true;
        for (const auto& [j, p] : validity.forbid[k].positions)
            if (position(space, s, j) != p) {
                all = false;
                break;
            }
        if (all) return static_cast<int>(k);
    }
    return -1;
}

class ConstraintFilter final : public StateFilter {
public:
    ConstraintFilter(const Space& space, const Validity& validity)
        : space_(space), validity_(validity), labels_(label_constants(space)),
          evaluators_([this] { return Evaluator(space_, validity_, labels_); }) {}
    bool valid(StateIndex s) const override {
        if (forbidden_by(space_, validity_, s) >= 0) return false;
        return validity_.constraints.empty() || evaluators_.local().violated(space_, s) < 0;
    }

private:
    const Space& space_;
    const Validity& validity_;
    const Labels labels_;
    mutable tbb::enumerable_thread_specific<Evaluator> evaluators_;
};

}  // namespace

void check_constraints(const Space& space, const Validity& validity, const std::string& source) {
    const auto labels = label_constants(space);
    std::vector<double> values(space.factors.size(), 0);
    for (const Constraint& c : validity.constraints) {
        const std::string& e = c.expression;
        for (std::size_t i = 0; i < e.size(); ++i)
            if (e[i] == '=' && (i == 0 || std::string("=!<>").find(e[i - 1]) == std::string::npos) &&
                (i + 1 == e.size() || e[i + 1] != '='))
                throw Error(source, c.line, "constraint '" + e + "' assigns with '='", "compare with ==");
        mu::Parser p;
        try {
            define_names(p, space, labels, values);
        } catch (const std::invalid_argument& err) {
            throw Error(source, c.line, err.what(),
                        "rename the factor (short, not a muParser function or constant name)");
        }
        try {
            p.SetExpr(e);
            p.Eval();
        } catch (const mu::Parser::exception_type& err) {
            std::string token = err.GetToken();
            while (!token.empty() && token.back() == ' ') token.pop_back();
            if (err.GetCode() == mu::ecUNASSIGNABLE_TOKEN && labels.count(token))
                throw Error(
                    source, c.line,
                    "constraint '" + e + "': label '" + token + "' has different positions in different factors",
                    "compare with the position number instead");
            if (err.GetCode() == mu::ecUNASSIGNABLE_TOKEN && is_identifier(token))
                throw Error(source, c.line, "constraint '" + e + "': unknown name '" + token + "'",
                            "use factor names and their labels");
            throw Error(source, c.line, "constraint '" + e + "': " + err.GetMsg(),
                        "muParser syntax: == != < <= && || ! ( )");
        }
    }
}

std::unique_ptr<StateFilter> make_state_filter(const Space& space, const Validity& validity) {
    if (validity.everything_valid()) return nullptr;
    return std::make_unique<ConstraintFilter>(space, validity);
}

std::optional<std::string> invalid_reason(const Space& space, const Validity& validity, StateIndex s) {
    if (const int k = forbidden_by(space, validity, s); k >= 0)
        return "is forbidden by " + validity.forbid[k].text + " (line " + std::to_string(validity.forbid[k].line) + ")";
    if (validity.constraints.empty()) return std::nullopt;
    Evaluator evaluator(space, validity, label_constants(space));
    if (const int c = evaluator.violated(space, s); c >= 0)
        return "violates the constraint '" + validity.constraints[c].expression + "' (line " +
               std::to_string(validity.constraints[c].line) + ")";
    return std::nullopt;
}

}  // namespace rrcf
