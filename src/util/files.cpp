#include "util/files.hpp"

#include <fcntl.h>
#include <openssl/evp.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <vector>

#include "rrcf/error.hpp"

namespace rrcf::files {

namespace {
// A pipe (`<(cmd)`, /dev/stdin) may be read as a stream; a device such as
// /dev/zero never ends, and a socket or directory is no input file.
enum class Kind { regular, pipe };

Kind require_input(const std::string& path, const std::string& hint, bool pipe_ok) {
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) throw Error(path, "no such file", hint);
    if (S_ISDIR(st.st_mode)) throw Error(path, "is a directory, not a file", hint);
    if (S_ISREG(st.st_mode)) return Kind::regular;
    if (S_ISFIFO(st.st_mode) && pipe_ok) return Kind::pipe;
    throw Error(path, pipe_ok ? "is not a regular file or a pipe" : "is not a regular file",
                hint.empty() ? "give a file" : hint);
}

std::string too_large(std::uint64_t bytes, std::uint64_t max_bytes) {
    return "is larger than " + std::to_string(max_bytes >> 20) + " MiB (" + std::to_string(bytes) + " bytes or more)";
}

// Reads fd to its end, at most max_bytes; `path` names it in errors. Does not close fd.
std::string read_all(int fd, const std::string& path, const std::string& hint, std::uint64_t max_bytes) {
    std::string text;
    struct stat st {};
    if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode)) {
        if (static_cast<std::uint64_t>(st.st_size) > max_bytes)
            throw Error(path, too_large(static_cast<std::uint64_t>(st.st_size), max_bytes), hint);
        text.reserve(static_cast<std::size_t>(st.st_size));
    }
    char buf[1 << 16];
    for (;;) {
        const ssize_t n = ::read(fd, buf, sizeof buf);
        if (n == 0) break;
        if (n < 0) {
            if (errno == EINTR) continue;
            throw Error(path, std::string("cannot read the file: ") + std::strerror(errno), hint);
        }
        if (text.size() + static_cast<std::size_t>(n) > max_bytes)
            throw Error(path, too_large(text.size() + static_cast<std::size_t>(n), max_bytes), hint);
        text.append(buf, static_cast<std::size_t>(n));
    }
    return text;
}
}  // namespace

std::string read(const std::string& path, const std::string& hint, std::uint64_t max_bytes) {
    require_input(path, hint, true);
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) throw Error(path, std::string("cannot open the file: ") + std::strerror(errno), hint);
    struct Closer {
        int fd;
        ~Closer() { ::close(fd); }
    } closer{fd};
    return read_all(fd, path, hint, max_bytes);
}

std::string read_stdin(const std::string& hint, std::uint64_t max_bytes) {
    struct stat st {};
    if (::fstat(STDIN_FILENO, &st) != 0) throw Error("<stdin>", "is closed", hint);
    // A terminal is typed into and ends with Ctrl-D; any other device (/dev/zero) never ends.
    if (S_ISDIR(st.st_mode) || (S_ISCHR(st.st_mode) && !::isatty(STDIN_FILENO)) || S_ISBLK(st.st_mode))
        throw Error("<stdin>", "is a device or directory, not a file, pipe or terminal", hint);
    return read_all(STDIN_FILENO, "<stdin>", hint, max_bytes);
}

MappedFile::MappedFile(const std::string& path, const std::string& hint) {
    require_input(path, hint, false);
    const int fd = ::open(path.c_str(), O_RDONLY);
    if (fd < 0) throw Error(path, "cannot open the file", hint);
    struct stat st {};
    ::fstat(fd, &st);
    size_ = static_cast<std::size_t>(st.st_size);
    if (size_ > 0) {
        void* p = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd, 0);
        if (p == MAP_FAILED) {
            ::close(fd);
            throw Error(path, "cannot memory-map the file", hint);
        }
        data_ = static_cast<const unsigned char*>(p);
    }
    ::close(fd);
}

MappedFile::~MappedFile() {
    if (data_) ::munmap(const_cast<unsigned char*>(data_), size_);
}

namespace {
// OpenSSL's incremental SHA-256, as lower-case hex.
class Sha256 {
public:
    Sha256() : ctx_(EVP_MD_CTX_new(), EVP_MD_CTX_free) { EVP_DigestInit_ex(ctx_.get(), EVP_sha256(), nullptr); }
    void update(const void* data, std::size_t size) { EVP_DigestUpdate(ctx_.get(), data, size); }
    std::string hex() {
        unsigned char md[EVP_MAX_MD_SIZE];
        unsigned int len = 0;
        EVP_DigestFinal_ex(ctx_.get(), md, &len);
        std::string out;
        char two[3];
        for (unsigned int i = 0; i < len; ++i) {
            std::snprintf(two, sizeof two, "%02x", md[i]);
            out += two;
        }
        return out;
    }

private:
    std::unique_ptr<EVP_MD_CTX, void (*)(EVP_MD_CTX*)> ctx_;
};
}  // namespace

std::string sha256(const std::string& path) {
    require_input(path, "", false);
    std::ifstream in(path, std::ios::binary);
    Sha256 hash;
    std::vector<char> buf(1 << 20);
    while (in) {
        in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
        hash.update(buf.data(), static_cast<std::size_t>(in.gcount()));
    }
    return hash.hex();
}

std::string sha256_of_bytes(std::string_view bytes) {
    Sha256 hash;
    hash.update(bytes.data(), bytes.size());
    return hash.hex();
}

}  // namespace rrcf::files
