#pragma once
// Small file helpers shared by the loaders and writers (private to src/).
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace rrcf::files {

// The whole file as bytes. A regular file or a pipe (`<(cmd)`), at most
// `max_bytes` (1 GiB unless a format needs more: a checkpoint holds a visited
// set); rrcf::Error (file, what, hint) when it is missing, a directory, a device
// (/dev/zero), larger than that or unreadable.
inline constexpr std::uint64_t kMaxReadBytes = std::uint64_t{1} << 30;
std::string read(const std::string& path, const std::string& hint, std::uint64_t max_bytes = kMaxReadBytes);
// The same of standard input ("<stdin>" in errors): a file, a pipe or a
// terminal; a device such as /dev/zero is refused rather than read for ever.
std::string read_stdin(const std::string& hint, std::uint64_t max_bytes = kMaxReadBytes);

// A read-only memory map of a whole regular file (never a pipe or a device);
// unmapped on destruction.
class MappedFile {
public:
    MappedFile(const std::string& path, const std::string& hint);
    ~MappedFile();
    MappedFile(const MappedFile&) = delete;
    MappedFile& operator=(const MappedFile&) = delete;
    const unsigned char* data() const { return data_; }
    std::size_t size() const { return size_; }

private:
    const unsigned char* data_ = nullptr;
    std::size_t size_ = 0;
};

// Lower-case hex SHA-256 of a regular file's bytes.
std::string sha256(const std::string& path);
// The same of bytes in memory.
std::string sha256_of_bytes(std::string_view bytes);

}  // namespace rrcf::files
