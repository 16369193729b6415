#include "rrcf/output.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "rrcf/error.hpp"

namespace rrcf {

void write_output(const std::string& path, const std::string& content, bool overwrite) {
    struct stat st {};
    if (::stat(path.c_str(), &st) == 0) {
        if (S_ISDIR(st.st_mode)) throw Error(path, "is a directory", "give a file name for the output");
        if (!overwrite) throw Error(path, "already exists", "pass --overwrite to replace it");
    }
    const std::filesystem::path target(path);
    const std::string dir = target.has_parent_path() ? target.parent_path().string() : ".";
    std::string tmp = dir + "/." + target.filename().string() + ".tmp.XXXXXX";
    const int fd = ::mkstemp(tmp.data());
    if (fd < 0) throw Error(path, std::string("cannot write here: ") + std::strerror(errno), "check the directory exists and is writable");
    std::size_t done = 0;
    while (done < content.size()) {
        const ssize_t n = ::write(fd, content.data() + done, content.size() - done);
        if (n <= 0) {
            const int err = errno;
            ::close(fd);
            ::unlink(tmp.c_str());
            throw Error(path, std::string("write failed: ") + std::strerror(err), "check free disk space");
        }
        done += static_cast<std::size_t>(n);
    }
    ::fchmod(fd, 0644);
    if (::fsync(fd) != 0 || ::close(fd) != 0 || ::rename(tmp.c_str(), path.c_str()) != 0) {
        const int err = errno;
        ::unlink(tmp.c_str());
        throw Error(path, std::string("cannot write: ") + std::strerror(err), "check the directory is writable");
    }
}

}  // namespace rrcf
