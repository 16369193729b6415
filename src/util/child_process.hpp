#pragma once
// A program rrcf talks to over pipes (a process policy): started once, fed on
// its stdin, read on its stdout, its stderr kept for error messages, and ended
// with its whole process group when this object goes away, so no child outlives
// rrcf; nor rrcf's own death, even by SIGKILL: a small warden process then
// kills the group (the program, a shell's children, the program's own children).
// Not thread-safe: one caller at a time (CachedPolicy serializes them).
#include <sys/types.h>

#include <atomic>
#include <chrono>
#include <functional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace rrcf {

// How an exchange with the child failed; `what` reads after "the program ".
struct ChildFailure {
    enum Kind { exited, timed_out, interrupted, stopped_reading, stray_output } kind;
    std::string what;
    int signal = 0;  // exited: the signal that killed the child, 0 when it exited by itself
};

class ChildProcess {
public:
    // Runs argv (argv[0] looked up in PATH) in `cwd` ("" = here), in its own
    // process group so that a terminal's ^C reaches rrcf, not the child.
    // Throws ChildFailure{exited} when it cannot be started.
    // `env` is set for the child over rrcf's own environment.
    ChildProcess(const std::vector<std::string>& argv, const std::string& cwd,
                 const std::vector<std::pair<std::string, std::string>>& env = {});
    ~ChildProcess();
    ChildProcess(const ChildProcess&) = delete;
    ChildProcess& operator=(const ChildProcess&) = delete;

    // Writes `request`, then reads into `reply` until `complete(reply)` is true,
    // reading while writing (a child may answer before it has read all). Throws
    // ChildFailure when output nobody asked for is waiting, the child exits or
    // closes a pipe, nothing completes the reply within `timeout`, or
    // *interrupt becomes true and the reply does not complete within 2 s more.
    void exchange(std::string_view request, std::string& reply, const std::function<bool(const std::string&)>& complete,
                  std::chrono::milliseconds timeout, const std::atomic<bool>* interrupt);

    // The last lines the child wrote to stderr (at most `lines`), joined by " | ".
    std::string stderr_tail(std::size_t lines = 5) const;

private:
    void drain_stderr();
    bool exited();                   // without reaping it
    std::string exit_description();  // waits briefly for the child, then says how it ended
    ChildFailure ended();            // the failure of a child that exited, with its signal
    void end();

    pid_t pid_ = -1;
    pid_t warden_ = -1;  // kills the child's group if rrcf dies (start_warden in the .cpp)
    int lifeline_ = -1;  // the warden's pipe: EOF when rrcf dies
    int to_child_ = -1, from_child_ = -1, child_err_ = -1;
    std::string stderr_;   // the last few KiB
    bool failed_ = false;  // an exchange failed: end() stops the child without waiting for it
    bool exited_ = false;
    int exit_code_ = 0, exit_status_ = 0;  // siginfo si_code (CLD_EXITED, CLD_KILLED, ...) and si_status
};

}  // namespace rrcf
