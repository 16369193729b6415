#include "rrcf/output.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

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
    if (::stat(path.c_str(), &st) == 0) {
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
    const ByteSink sink = [&](const char* data, std::size_t size) {
        for (std::size_t done = 0; done < size && !failure;) {
            const ssize_t n = ::write(fd, data + done, size - done);
            if (n < 0 && errno == EINTR) continue;
            if (n <= 0)
                failure = n < 0 ? errno : ENOSPC;
            else
                done += static_cast<std::size_t>(n);
        }
    };
    try {
        produce(sink);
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
    if (tmp_.empty()) return;
    if (::rename(tmp_.c_str(), path_.c_str()) != 0) {
        const int err = errno;
        ::unlink(tmp_.c_str());
        tmp_.clear();
        throw OutputError(path_, std::string("cannot write: ") + std::strerror(err),
                          "check free disk space and permissions");
    }
    tmp_.clear();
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
