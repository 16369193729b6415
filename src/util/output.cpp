#include "rrcf/output.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <vector>

#include "rrcf/error.hpp"
#include "util/files.hpp"

namespace rrcf {

namespace {

std::string directory_of(const std::string& path) {
    const std::filesystem::path target(path);
    return target.has_parent_path() ? target.parent_path().string() : ".";
}

}  // namespace

void check_output_path(const std::string& path, bool overwrite) {
    struct stat st {};
    if (::lstat(path.c_str(), &st) == 0) {
        // rrcf replaces files and never writes through a link: a planted link
        // must not decide where the bytes go, nor be silently replaced.
        if (S_ISLNK(st.st_mode))
            throw OutputError(path, "is a symbolic link", "remove the link, or give the path of the file it names");
        if (S_ISDIR(st.st_mode)) throw OutputError(path, "is a directory", "give a file name for the output");
        if (!overwrite) throw OutputError(path, "already exists", "pass --overwrite to replace it");
    }
    const std::string dir = directory_of(path);
    if (::stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode))
        throw OutputError(path, "cannot write here: its directory does not exist", "create " + dir + " first");
    if (::access(dir.c_str(), W_OK | X_OK) != 0)
        throw OutputError(path, "cannot write here: " + std::string(std::strerror(errno)),
                          "check the directory is writable");
}

PendingOutput::PendingOutput(std::string path, bool overwrite, const std::function<void(const ByteSink&)>& produce)
    : path_(std::move(path)) {
    check_output_path(path_, overwrite);
    const std::filesystem::path target(path_);
    std::string tmp = directory_of(path_) + "/." + target.filename().string() + ".tmp.XXXXXX";
    const int fd = ::mkstemp(tmp.data());
    if (fd < 0)
        throw OutputError(path_, std::string("cannot write here: ") + std::strerror(errno),
                          "check the directory exists and is writable");
    int failure = 0;
    const auto write_all = [&](const char* data, std::size_t size) {
        for (std::size_t done = 0; done < size && !failure;) {
            const ssize_t n = ::write(fd, data + done, size - done);
            if (n < 0 && errno == EINTR) continue;
            if (n <= 0)
                failure = n < 0 ? errno : ENOSPC;
            else
                done += static_cast<std::size_t>(n);
        }
    };
    // Producers may hand over a few bytes at a time (a mask's 8-byte indices:
    // millions of them); the sink gathers them into writes of 1 MiB.
    constexpr std::size_t kBuffer = std::size_t{1} << 20;
    std::string buffer;
    buffer.reserve(kBuffer);
    const ByteSink sink = [&](const char* data, std::size_t size) {
        if (buffer.size() + size > kBuffer) {
            write_all(buffer.data(), buffer.size());
            buffer.clear();
        }
        if (size >= kBuffer)
            write_all(data, size);
        else
            buffer.append(data, size);
    };
    try {
        produce(sink);
        write_all(buffer.data(), buffer.size());
    } catch (...) {
        ::close(fd);
        ::unlink(tmp.c_str());
        throw;
    }
    ::fchmod(fd, 0644);
    if (!failure && ::fsync(fd) != 0) failure = errno;
    if (::close(fd) != 0 && !failure) failure = errno;
    if (failure) {
        ::unlink(tmp.c_str());
        throw OutputError(path_, std::string("cannot write: ") + std::strerror(failure),
                          "check free disk space and permissions");
    }
    tmp_ = std::move(tmp);
}

PendingOutput::PendingOutput(std::string path, bool overwrite, const std::string& content)
    : PendingOutput(std::move(path), overwrite, [&](const ByteSink& sink) { sink(content.data(), content.size()); }) {}

PendingOutput::PendingOutput(PendingOutput&& other) noexcept
    : path_(std::move(other.path_)), tmp_(std::move(other.tmp_)) {
    other.tmp_.clear();
}

PendingOutput::~PendingOutput() {
    if (!tmp_.empty()) ::unlink(tmp_.c_str());
}

void PendingOutput::commit() {
    std::vector<PendingOutput> one;
    one.push_back(std::move(*this));
    commit_all(one);
}

namespace {

// One output put in place, undoably: a file it replaces is kept under a
// hard link until the whole set is in place.
struct Placed {
    std::string path, backup;  // backup empty: there was no file before
};

void undo(const std::vector<Placed>& placed) {
    for (auto p = placed.rbegin(); p != placed.rend(); ++p) {
        if (p->backup.empty())
            ::unlink(p->path.c_str());
        else
            ::rename(p->backup.c_str(), p->path.c_str());
    }
}

}  // namespace

void commit_all(std::vector<PendingOutput>& outputs) {
    std::vector<Placed> placed;
    for (PendingOutput& o : outputs) {
        if (o.tmp_.empty()) continue;
        Placed p{o.path_, {}};
        struct stat st {};
        if (::lstat(o.path_.c_str(), &st) == 0 && S_ISREG(st.st_mode)) {
            p.backup = o.tmp_ + ".old";
            if (::link(o.path_.c_str(), p.backup.c_str()) != 0) p.backup.clear();
        }
        if (::rename(o.tmp_.c_str(), o.path_.c_str()) != 0) {
            const int err = errno;
            if (!p.backup.empty()) ::unlink(p.backup.c_str());
            undo(placed);
            for (PendingOutput& left : outputs)
                if (!left.tmp_.empty()) ::unlink(left.tmp_.c_str()), left.tmp_.clear();
            throw OutputError(o.path_, std::string("cannot write: ") + std::strerror(err),
                              "check free disk space and permissions");
        }
        o.tmp_.clear();
        placed.push_back(std::move(p));
    }
    for (const Placed& p : placed)
        if (!p.backup.empty()) ::unlink(p.backup.c_str());
}

void write_output_streamed(const std::string& path, bool overwrite,
                           const std::function<void(const ByteSink&)>& produce) {
    PendingOutput(path, overwrite, produce).commit();
}

void write_output(const std::string& path, const std::string& content, bool overwrite) {
    PendingOutput(path, overwrite, content).commit();
}

std::string read_text_file(const std::string& path, const std::string& hint) { return files::read(path, hint); }

}  // namespace rrcf
