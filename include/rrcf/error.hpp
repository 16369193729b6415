#pragma once
// The one error type of rrcf: what went wrong, where (file and line), and a hint.
// The CLI turns it into `rrcf: error: <file>[:<line>]: <what> (<hint>)`.
#include <stdexcept>
#include <string>

namespace rrcf {

class Error : public std::runtime_error {
public:
    Error(std::string file, int line, std::string what, std::string hint = {});
    Error(std::string file, std::string what, std::string hint = {})
        : Error(std::move(file), 0, std::move(what), std::move(hint)) {}

    const std::string& file() const { return file_; }
    int line() const { return line_; }  // 0 when unknown
    const std::string& message() const { return message_; }
    const std::string& hint() const { return hint_; }

    // The single-line form printed by the CLI (without the "rrcf: error: " prefix).
    std::string one_line() const;

private:
    std::string file_;
    int line_;
    std::string message_;
    std::string hint_;
};

// An Error raised by writing an output rather than by an input: a full disk, a
// missing directory, a permission. A batch tells it from a seed's own failure
// (the seed is retried by --resume, never recorded as failed).
class OutputError : public Error {
public:
    using Error::Error;
};

// An Error of the policy itself rather than of one state: a policy program
// that failed can answer nothing more. A batch stops on it (the seeds left are
// redone by --resume once the program is fixed) instead of blaming each seed.
class PolicyFailure : public Error {
public:
    using Error::Error;
};

// A signal (SIGINT, SIGTERM) arrived while the policy was answering and the
// answer did not come: the work in flight is abandoned, as for any interrupt
// (exit 130; a batch records the seed in flight by no file).
class InterruptedError : public Error {
public:
    using Error::Error;
};

}  // namespace rrcf
