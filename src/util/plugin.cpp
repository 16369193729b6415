#include "util/plugin.hpp"

#include <dlfcn.h>
#include <elf.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>

#include "rrcf/error.hpp"

namespace rrcf {

namespace fs = std::filesystem;

namespace {

constexpr const char* kReinstall = "reinstall rrcf, so that the binary and its modules come from one build";

// A descriptor closed on every path out.
struct Fd {
    int fd = -1;
    explicit Fd(int f) : fd(f) {}
    Fd(const Fd&) = delete;
    Fd& operator=(const Fd&) = delete;
    ~Fd() {
        if (fd >= 0) ::close(fd);
    }
};

// Code rrcf runs must be as safe from other users as the binary itself: owned
// by root or by the binary's owner, and not writable by everyone.
void check_owner(const fs::path& shown, const std::string& which, const fs::path& at, const struct stat& st,
                 uid_t binary_owner) {
    if (st.st_uid != 0 && st.st_uid != binary_owner)
        throw Error(shown.string(),
                    which + " is owned by a user other than root and rrcf's owner: rrcf does not load it",
                    "reinstall rrcf as its owner or as root");
    if (st.st_mode & S_IWOTH)
        throw Error(shown.string(), which + " is writable by everyone: rrcf does not load it",
                    "chmod o-w " + at.lexically_normal().string());
}

// The module `file` under base/lib/rrcf/, each step opened from the descriptor
// of the one before and checked through its own descriptor, so that what is
// checked is what is loaded (a link followed is checked where it leads, and a
// directory swapped after its check is not looked at again); nullopt when it
// is not there.
std::optional<int> open_module(const fs::path& base, const std::string& file, uid_t binary_owner) {
    const fs::path shown = (base / "lib" / "rrcf" / file).lexically_normal();
    Fd dir(::open(base.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
    if (dir.fd < 0) return std::nullopt;
    fs::path at = base;
    for (const char* step : {"lib", "rrcf"}) {
        Fd next(::openat(dir.fd, step, O_RDONLY | O_DIRECTORY | O_CLOEXEC));
        if (next.fd < 0) return std::nullopt;
        struct stat st = {};
        if (::fstat(next.fd, &st) != 0) return std::nullopt;
        at /= step;
        check_owner(shown, std::string("its directory ") + step, at, st, binary_owner);
        std::swap(dir.fd, next.fd);
    }
    // O_NONBLOCK: a FIFO in its place must not hang the open.
    const int fd = ::openat(dir.fd, file.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
        if (errno == ENOENT) return std::nullopt;
        throw Error(shown.string(), std::string("cannot be opened (") + std::strerror(errno) + ")",
                    "check its permissions, or " + std::string(kReinstall));
    }
    Fd module(fd);
    struct stat st = {};
    if (::fstat(module.fd, &st) != 0 || !S_ISREG(st.st_mode))
        throw Error(shown.string(), "is not a regular file", kReinstall);
    check_owner(shown, "this module", shown, st, binary_owner);
    module.fd = -1;
    return fd;
}

struct Found {
    int fd;
    std::string path;  // as shown in errors
};

// lib/rrcf/ beside the binary, then one directory up: the build tree and an install.
Found find_module(const std::string& name, const std::string& what) {
    std::error_code ec;
    const fs::path binary = fs::read_symlink("/proc/self/exe", ec);
    struct stat own = {};
    if (ec || ::stat("/proc/self/exe", &own) != 0)
        throw Error("/proc/self/exe", "cannot be read, so rrcf cannot find its modules", "mount /proc");
    const std::string file = name + ".so";
    const fs::path beside = binary.parent_path(), up = (beside / "..").lexically_normal();
    for (const fs::path& base : {beside, up})
        if (const auto fd = open_module(base, file, own.st_uid))
            return {*fd, (base / "lib" / "rrcf" / file).lexically_normal().string()};
    throw Error((beside / "lib" / "rrcf" / file).string(),
                "not found, nor " + (up / "lib" / "rrcf" / file).string() + ": " + what + " need this module of rrcf",
                "rebuild rrcf with make, or reinstall it with its lib/rrcf directory");
}

// dlerror() names the file it was given (/proc/self/fd/N): the reason alone.
std::string load_error() {
    const char* why = ::dlerror();
    std::string text = why ? why : "unknown reason";
    if (text.rfind("/proc/self/fd/", 0) == 0)
        if (const auto colon = text.find(": "); colon != std::string::npos) text = text.substr(colon + 2);
    return text;
}

// Checks the API's header against this build's; `fail` unloads and throws.
template <class Fail>
void check_header(const void* api, std::size_t api_size, Fail&& fail) {
    const auto* header = static_cast<const PluginHeader*>(api);
    if (!header || !header->version || !header->build) fail("is not rrcf's module: its entry returns no header");
    if (std::strcmp(header->version, kVersion) != 0)
        fail(std::string("comes from rrcf ") + header->version + ", the binary is rrcf " + kVersion);
    if (std::strcmp(header->build, kBuildId) != 0 || header->size != api_size)
        fail(std::string("comes from another build of rrcf ") + kVersion +
             " (compiled against other headers or settings: build " + header->build + ", the binary's " + kBuildId +
             ")");
}

// A truncated or damaged module would be mapped past its end by the loader
// and kill rrcf with SIGBUS: its ELF header, program headers and every loaded
// segment must lie inside the file, and it must be a 64-bit shared object of
// this machine.
void check_elf(int fd, const std::string& path) {
    struct stat st = {};
    if (::fstat(fd, &st) != 0) throw Error(path, "cannot be read", kReinstall);
    const std::uint64_t size = static_cast<std::uint64_t>(st.st_size);
    const auto damaged = [&](const std::string& why) { throw Error(path, "is damaged: " + why, kReinstall); };
    Elf64_Ehdr eh = {};
    if (size < sizeof eh || ::pread(fd, &eh, sizeof eh, 0) != static_cast<ssize_t>(sizeof eh))
        damaged("shorter than an ELF header");
    if (std::memcmp(eh.e_ident, ELFMAG, SELFMAG) != 0) damaged("not an ELF file");
    if (eh.e_ident[EI_CLASS] != ELFCLASS64 || eh.e_type != ET_DYN || eh.e_phentsize != sizeof(Elf64_Phdr))
        damaged("not a 64-bit shared object");
    const auto inside = [&](std::uint64_t offset, std::uint64_t bytes) {
        return offset <= size && bytes <= size - offset;
    };
    if (!inside(eh.e_phoff, std::uint64_t{eh.e_phnum} * sizeof(Elf64_Phdr)))
        damaged("its program headers run past its end");
    if (eh.e_shnum && !inside(eh.e_shoff, std::uint64_t{eh.e_shnum} * eh.e_shentsize))
        damaged("its section headers run past its end (truncated?)");
    for (std::uint16_t i = 0; i < eh.e_phnum; ++i) {
        Elf64_Phdr ph = {};
        const auto at = static_cast<off_t>(eh.e_phoff + i * sizeof ph);
        if (::pread(fd, &ph, sizeof ph, at) != static_cast<ssize_t>(sizeof ph)) damaged("cannot read a program header");
        if (ph.p_type == PT_LOAD && !inside(ph.p_offset, ph.p_filesz))
            damaged("a segment runs past its end (truncated?)");
    }
}

const void* open_plugin(const std::string& name, const char* entry, const std::string& what, std::size_t api_size) {
    const Found found = find_module(name, what);
    Fd module(found.fd);
    check_elf(module.fd, found.path);
    // The descriptor is what was checked: load it, not the path again.
    const std::string by_fd = "/proc/self/fd/" + std::to_string(module.fd);
    void* handle = ::dlopen(by_fd.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle)
        throw Error(found.path, "cannot be loaded (" + load_error() + ")",
                    "install the libraries it needs with scripts/install-deps.sh, or " + std::string(kReinstall));
    const auto fail = [&](const std::string& why) {
        ::dlclose(handle);
        throw Error(found.path, why, kReinstall);
    };
    const auto api_of = reinterpret_cast<const void* (*)()>(::dlsym(handle, entry));
    if (!api_of) fail(std::string("is not rrcf's module: it has no ") + entry);
    const void* api = api_of();
    check_header(api, api_size, fail);
    // Kept open while the module stays loaded: the loader knows it by the name
    // /proc/self/fd/N, and a second module opened on a reused N would be taken
    // for this one.
    module.fd = -1;
    return api;
}

}  // namespace

const void* load_plugin(const std::string& name, const char* entry, const std::string& what, std::size_t api_size) {
    static std::mutex mutex;
    static std::map<std::string, const void*> loaded;
    const std::lock_guard lock(mutex);
    auto it = loaded.find(name);
    if (it == loaded.end()) it = loaded.emplace(name, open_plugin(name, entry, what, api_size)).first;
    return it->second;
}

}  // namespace rrcf
