#include "util/files.hpp"

#include <fcntl.h>
#include <openssl/evp.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <vector>

#include "rrcf/error.hpp"

namespace rrcf::files {

namespace {
void require_regular(const std::string& path, const std::string& hint) {
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) throw Error(path, "no such file", hint);
    if (S_ISDIR(st.st_mode)) throw Error(path, "is a directory, not a file", hint);
}
}  // namespace

std::string read(const std::string& path, const std::string& hint) {
    require_regular(path, hint);
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(path, "cannot read the file", hint);
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
}

MappedFile::MappedFile(const std::string& path, const std::string& hint) {
    require_regular(path, hint);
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
    require_regular(path, "");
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
