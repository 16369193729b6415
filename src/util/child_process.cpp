#include "util/child_process.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <sstream>
#include <thread>

extern char** environ;

namespace rrcf {

namespace {

constexpr std::size_t kStderrKept = 8192;
constexpr std::chrono::milliseconds kExitGrace{2000};       // for a child to exit once its stdin is closed
constexpr std::chrono::milliseconds kTermGrace{1000};       // for it to act on SIGTERM
constexpr std::chrono::milliseconds kInterruptGrace{2000};  // for the answer in flight after a signal

// argv[0] as a path: as given when it holds a '/', else the first match in PATH
// (looked up here because the forked child may only make async-signal-safe calls).
std::string program_path(const std::string& name) {
    if (name.find('/') != std::string::npos) return name;
    const char* path = std::getenv("PATH");
    std::string dirs = path ? path : "/usr/local/bin:/usr/bin:/bin";
    for (std::size_t start = 0; start <= dirs.size();) {
        const std::size_t end = std::min(dirs.find(':', start), dirs.size());
        const std::string dir = dirs.substr(start, end - start);
        const std::string candidate = (dir.empty() ? "." : dir) + "/" + name;
        if (::access(candidate.c_str(), X_OK) == 0) return candidate;
        start = end + 1;
    }
    return {};
}

void close_fd(int& fd) {
    if (fd >= 0) ::close(fd);
    fd = -1;
}

// Writes what it can without blocking; false when the child closed its stdin.
// SIGPIPE is blocked around the write and a pending one swallowed, so a child
// that stops reading is an error here, not the death of rrcf.
bool write_some(int fd, std::string_view& rest) {
    sigset_t pipe_set, old;
    sigemptyset(&pipe_set);
    sigaddset(&pipe_set, SIGPIPE);
    sigset_t pending;
    sigpending(&pending);
    const bool was_pending = sigismember(&pending, SIGPIPE);
    pthread_sigmask(SIG_BLOCK, &pipe_set, &old);
    const ssize_t n = ::write(fd, rest.data(), rest.size());
    const int err = errno;
    if (n < 0 && err == EPIPE && !was_pending) {
        const timespec zero{0, 0};
        sigtimedwait(&pipe_set, nullptr, &zero);
    }
    pthread_sigmask(SIG_SETMASK, &old, nullptr);
    if (n > 0) rest.remove_prefix(static_cast<std::size_t>(n));
    return !(n < 0 && err == EPIPE);
}

// The warden: a process forked from rrcf that waits on a pipe only rrcf holds
// open and, when that pipe reaches EOF (rrcf died, even by SIGKILL), kills the
// program's whole process group. PR_SET_PDEATHSIG reaches only the direct
// child, not a shell's program nor the program's own children. Async-signal-
// safe calls only (rrcf has threads); every other descriptor is closed, so the
// warden holds none of the program's pipes. Returns its pid, or -1 (then only
// PR_SET_PDEATHSIG guards).
pid_t start_warden(pid_t group, int& lifeline) {
    int life[2];
    if (::pipe2(life, O_CLOEXEC) != 0) return -1;
    const pid_t warden = ::fork();
    if (warden == 0) {
        ::setpgid(0, 0);  // a terminal's ^C or a scheduler's group signal must not end it first
        struct sigaction ignore {};
        ignore.sa_handler = SIG_IGN;
        for (int sig : {SIGINT, SIGTERM, SIGHUP, SIGPIPE, SIGQUIT}) ::sigaction(sig, &ignore, nullptr);
        sigset_t none;
        sigemptyset(&none);
        ::sigprocmask(SIG_SETMASK, &none, nullptr);
        const unsigned keep = static_cast<unsigned>(life[0]);
        if (keep > 0) ::close_range(0, keep - 1, 0);
        ::close_range(keep + 1, ~0U, 0);
        char c;
        while (::read(life[0], &c, 1) != 0 && errno == EINTR) {}
        ::kill(-group, SIGKILL);
        ::_exit(0);
    }
    ::close(life[0]);
    if (warden < 0) {
        ::close(life[1]);
        return -1;
    }
    lifeline = life[1];
    return warden;
}

}  // namespace

ChildProcess::ChildProcess(const std::vector<std::string>& argv, const std::string& cwd,
                           const std::vector<std::pair<std::string, std::string>>& env) {
    if (argv.empty()) throw ChildFailure{ChildFailure::exited, "has an empty command"};
    const std::string path = program_path(argv[0]);
    if (path.empty()) throw ChildFailure{ChildFailure::exited, "'" + argv[0] + "' is not found in PATH"};
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    // The environment, built before fork (the child may only make async-signal-safe calls).
    std::vector<std::string> entries;
    for (char** e = environ; *e; ++e) {
        const std::string entry = *e;
        const std::string name = entry.substr(0, entry.find('='));
        if (std::none_of(env.begin(), env.end(), [&](const auto& kv) { return kv.first == name; }))
            entries.push_back(entry);
    }
    for (const auto& [name, value] : env) entries.push_back(name + "=" + value);
    std::vector<char*> envp;
    for (std::string& e : entries) envp.push_back(e.data());
    envp.push_back(nullptr);

    int in[2], out[2], err[2], exec_error[2];
    if (::pipe2(in, O_CLOEXEC) || ::pipe2(out, O_CLOEXEC) || ::pipe2(err, O_CLOEXEC) || ::pipe2(exec_error, O_CLOEXEC))
        throw ChildFailure{ChildFailure::exited, std::string("cannot be started: ") + std::strerror(errno)};
    const pid_t parent = ::getpid();
    pid_ = ::fork();
    if (pid_ < 0) throw ChildFailure{ChildFailure::exited, std::string("cannot be started: ") + std::strerror(errno)};
    if (pid_ == 0) {  // the child: async-signal-safe calls only
        ::setpgid(0, 0);
        ::prctl(PR_SET_PDEATHSIG, SIGKILL);
        if (::getppid() != parent) ::_exit(127);
        ::dup2(in[0], 0);
        ::dup2(out[1], 1);
        ::dup2(err[1], 2);
        struct sigaction dfl {};
        dfl.sa_handler = SIG_DFL;
        for (int s : {SIGPIPE, SIGINT, SIGTERM}) ::sigaction(s, &dfl, nullptr);
        sigset_t none;
        sigemptyset(&none);
        ::sigprocmask(SIG_SETMASK, &none, nullptr);
        if (!cwd.empty() && ::chdir(cwd.c_str()) != 0) {
            const int e = errno;
            (void)!::write(exec_error[1], &e, sizeof e);
            ::_exit(127);
        }
        ::execve(path.c_str(), args.data(), envp.data());
        const int e = errno;
        (void)!::write(exec_error[1], &e, sizeof e);
        ::_exit(127);
    }
    ::setpgid(pid_, pid_);  // also here, so the group exists before any signal is sent
    warden_ = start_warden(pid_, lifeline_);
    ::close(in[0]);
    ::close(out[1]);
    ::close(err[1]);
    ::close(exec_error[1]);
    to_child_ = in[1];
    from_child_ = out[0];
    child_err_ = err[0];
    int exec_errno = 0;
    ssize_t got;
    do got = ::read(exec_error[0], &exec_errno, sizeof exec_errno);
    while (got < 0 && errno == EINTR);
    ::close(exec_error[0]);
    for (int fd : {to_child_, from_child_, child_err_}) ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK);
    if (got == static_cast<ssize_t>(sizeof exec_errno)) {
        end();
        throw ChildFailure{ChildFailure::exited, "cannot be started: " + std::string(std::strerror(exec_errno)) +
                                                     (cwd.empty() ? "" : " (in " + cwd + ")")};
    }
}

ChildProcess::~ChildProcess() { end(); }

void ChildProcess::drain_stderr() {
    char buf[4096];
    for (;;) {
        const ssize_t n = ::read(child_err_, buf, sizeof buf);
        if (n <= 0) break;
        stderr_.append(buf, static_cast<std::size_t>(n));
    }
    if (stderr_.size() > kStderrKept) stderr_.erase(0, stderr_.size() - kStderrKept);
}

std::string ChildProcess::stderr_tail(std::size_t lines) const {
    std::vector<std::string> kept;
    std::size_t start = 0;
    while (start < stderr_.size()) {
        std::size_t end = stderr_.find('\n', start);
        if (end == std::string::npos) end = stderr_.size();
        std::string line = stderr_.substr(start, end - start);
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (!line.empty()) kept.push_back(line);
        start = end + 1;
    }
    std::string out;
    for (std::size_t i = kept.size() > lines ? kept.size() - lines : 0; i < kept.size(); ++i)
        out += (out.empty() ? "" : " | ") + kept[i];
    return out;
}

// Whether the child has exited (it stays a zombie: WNOWAIT, so that its group
// id cannot be reused before end() signals the group); its status in exit_code_ and exit_status_.
bool ChildProcess::exited() {
    if (exited_) return true;
    siginfo_t info{};
    if (::waitid(P_PID, static_cast<id_t>(pid_), &info, WEXITED | WNOHANG | WNOWAIT) != 0 || info.si_pid != pid_)
        return false;
    exited_ = true;
    exit_code_ = info.si_code;
    exit_status_ = info.si_status;
    return true;
}

std::string ChildProcess::exit_description() {
    // The child closed a pipe; it usually exits at once, so wait a little for its status.
    for (int i = 0; i < 200 && !exited(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    drain_stderr();
    if (!exited_) return "closed its output";
    if (exit_code_ == CLD_EXITED) return "exited with status " + std::to_string(exit_status_);
    if (exit_code_ == CLD_KILLED || exit_code_ == CLD_DUMPED)
        return std::string("was killed by signal ") + ::strsignal(exit_status_);
    return "ended";
}

ChildFailure ChildProcess::ended() {
    ChildFailure f{ChildFailure::exited, exit_description()};
    if (exited_ && (exit_code_ == CLD_KILLED || exit_code_ == CLD_DUMPED)) f.signal = exit_status_;
    return f;
}

void ChildProcess::exchange(std::string_view request, std::string& reply,
                            const std::function<bool(const std::string&)>& complete, std::chrono::milliseconds timeout,
                            const std::atomic<bool>* interrupt) {
    failed_ = true;  // until the reply is complete: a failure below ends the child without a grace period
    if (exited()) throw ended();
    char buf[1 << 16];
    if (const ssize_t stray = ::read(from_child_, buf, sizeof buf); stray > 0)
        throw ChildFailure{ChildFailure::stray_output, "wrote " + std::to_string(stray) +
                                                           (stray == sizeof buf ? " or more" : "") +
                                                           " bytes nobody asked for after its last answer"};
    auto deadline = std::chrono::steady_clock::now() + timeout;
    bool interrupted = false;
    std::string_view rest = request;
    while (!(rest.empty() && complete(reply))) {
        const auto now = std::chrono::steady_clock::now();
        if (!interrupted && interrupt && interrupt->load()) {
            // A signal: the answer in flight gets a moment to arrive, so the search can stop between calls.
            interrupted = true;
            deadline = std::min(deadline, now + kInterruptGrace);
        }
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - now);
        if (left.count() <= 0) {
            if (interrupted) throw ChildFailure{ChildFailure::interrupted, "was interrupted while answering"};
            std::ostringstream seconds;
            seconds << static_cast<double>(timeout.count()) / 1000.0;
            throw ChildFailure{ChildFailure::timed_out, "gave no complete answer within " + seconds.str() + " s" +
                                                            (reply.empty() ? " (it wrote nothing)" : "")};
        }
        pollfd fds[3] = {{from_child_, POLLIN, 0}, {child_err_, POLLIN, 0}, {to_child_, POLLOUT, 0}};
        const int n = ::poll(fds, rest.empty() ? 2 : 3, static_cast<int>(std::min<long>(left.count(), 100)));
        if (n < 0 && errno != EINTR) throw ChildFailure{ChildFailure::exited, std::strerror(errno)};
        if (n <= 0) {  // nothing to read: has it exited (while something else holds its pipes)?
            if (exited()) throw ended();
            continue;
        }
        if (fds[1].revents) drain_stderr();
        if (!rest.empty() && fds[2].revents) {
            if ((fds[2].revents & (POLLERR | POLLHUP)) || !write_some(to_child_, rest)) {
                // Whether the write or the read notices first is a race: a child that exited says so either way.
                ChildFailure how = ended();
                if (exited_) throw how;
                throw ChildFailure{ChildFailure::stopped_reading, "closed its input but is still running"};
            }
        }
        if (fds[0].revents) {
            const ssize_t got = ::read(from_child_, buf, sizeof buf);
            if (got > 0)
                reply.append(buf, static_cast<std::size_t>(got));
            else if (got == 0 || (errno != EAGAIN && errno != EINTR))
                throw ended();
        }
    }
    failed_ = false;
}

void ChildProcess::end() {
    if (pid_ <= 0) return;
    if (warden_ > 0) {  // rrcf ends the group itself below; the warden is for rrcf's own death
        ::kill(warden_, SIGKILL);
        while (::waitpid(warden_, nullptr, 0) < 0 && errno == EINTR) {}
        warden_ = -1;
    }
    close_fd(lifeline_);
    close_fd(to_child_);  // EOF on its stdin: a well-behaved child exits now
    auto wait_for = [this](std::chrono::milliseconds limit) {
        const auto until = std::chrono::steady_clock::now() + limit;
        while (!exited() && std::chrono::steady_clock::now() < until)
            std::this_thread::sleep_for(std::chrono::milliseconds(5));
        return exited_;
    };
    if (!wait_for(failed_ ? std::chrono::milliseconds(0) : kExitGrace)) {
        ::kill(-pid_, SIGTERM);
        ::kill(-pid_, SIGCONT);  // a stopped child cannot act on SIGTERM
        if (!wait_for(kTermGrace)) ::kill(-pid_, SIGKILL);
    }
    ::kill(-pid_, SIGKILL);  // whatever else the program started in its group (the leader is not reaped yet)
    int status = 0;
    while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {}
    close_fd(from_child_);
    close_fd(child_err_);
    pid_ = -1;
}

}  // namespace rrcf
