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

void write_output_streamed(const std::string& path, bool overwrite,
                           const std::function<void(const ByteSink&)>& produce) {
    struct stat st {};
    if (::stat(path.c_str(), &st) == 0) {
        if (S_ISDIR(st.st_mode)) throw Error(path, "is a directory", "give a file name for the output");
        if (!overwrite) throw Error(path, "already exists", "pass --overwrite to replace it");
    }
    const std::filesystem::path target(path);
    const std::string dir = target.has_parent_path() ? target.parent_path().string() : ".";
    std::string tmp = dir + "/." + target.filename().string() + ".tmp.XXXXXX";
    const int fd = ::mkstemp(tmp.data());
    if (fd < 0)
        throw Error(path, std::string("cannot write here: ") + std::strerror(errno),
                    "check the directory exists and is writable");
    int failure = 0;
    const ByteSink sink = [&](const char* data, std::size_t size) {
        for (std::size_t done = 0; done < size && !failure;) {
            const ssize_t n = ::write(fd, data + done, size - done);
            if (n <= 0)
                failure = errno ? errno : EIO;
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
    if (!failure && ::rename(tmp.c_str(), path.c_str()) != 0) failure = errno;
    if (failure) {
        ::unlink(tmp.c_str());
        throw Error(path, std::string("cannot write: ") + std::strerror(failure),
                    "check free disk space and permissions");
    }
}

std::string read_text_file(const std::string& path, const std::string& hint) { return files::read(path, hint); }

void write_output(const std::string& path, const std::string& content, bool overwrite) {
    write_output_streamed(path, overwrite, [&](const ByteSink& sink) { sink(content.data(), content.size()); });
}

}  // namespace rrcf
