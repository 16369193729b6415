#include "util/plugin.hpp"

#include <dlfcn.h>
#include <sys/stat.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <mutex>
#include <vector>

#include "rrcf/error.hpp"
#include "rrcf/version.hpp"

namespace rrcf {

namespace fs = std::filesystem;

namespace {

// lib/rrcf/ beside the binary, then one directory up: the build tree and an install.
std::vector<fs::path> places_of(const fs::path& binary, const std::string& file) {
    const fs::path dir = binary.parent_path();
    return {dir / "lib" / "rrcf" / file, (dir / ".." / "lib" / "rrcf" / file).lexically_normal()};
}

fs::path own_binary() {
    std::error_code ec;
    fs::path binary = fs::read_symlink("/proc/self/exe", ec);
    if (ec) throw Error("/proc/self/exe", "cannot be read, so rrcf cannot find its modules", "mount /proc");
    return binary;
}

// Code rrcf runs must be as safe from other users as the binary: a module, and
// its directory, owned by root or by the binary's owner and not writable by
// everyone (a copy of the binary in /tmp/x would otherwise run /tmp/lib/rrcf/).
void check_trusted(const fs::path& path, const fs::path& binary) {
    const auto stat_of = [&](const fs::path& p, struct stat& st) {
        if (::stat(p.c_str(), &st) != 0) throw Error(p.string(), "cannot be examined", "check its permissions");
    };
    struct stat own = {}, file = {}, dir = {};
    stat_of(binary, own);
    stat_of(path, file);
    stat_of(path.parent_path(), dir);
    for (const struct stat* st : {&file, &dir})
        if ((st->st_uid != 0 && st->st_uid != own.st_uid) || (st->st_mode & S_IWOTH))
            throw Error(path.string(),
                        std::string(st == &file ? "this module" : "its directory") +
                            " is owned by a user other than root and rrcf's owner, or writable by everyone, so "
                            "rrcf does not load it",
                        "reinstall rrcf, or chmod o-w it");
}

const void* open_plugin(const std::string& name, const char* entry, const std::string& what, std::size_t api_size) {
    const fs::path binary = own_binary();
    const std::vector<fs::path> places = places_of(binary, name + ".so");
    std::error_code ec;
    const auto found = std::find_if(places.begin(), places.end(), [&](const fs::path& p) { return fs::exists(p, ec); });
    if (found == places.end())
        throw Error(places.front().string(),
                    "not found (nor " + places.back().string() + "): " + what + " need this module of rrcf",
                    "rebuild rrcf (make), or reinstall it with its lib/rrcf directory");
    check_trusted(*found, binary);
    const std::string path = found->string();
    void* handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
        const char* why = ::dlerror();
        throw Error(path, "cannot load this module of rrcf (" + std::string(why ? why : "unknown reason") + ")",
                    "install what it needs: scripts/install-deps.sh");
    }
    const auto api_of = reinterpret_cast<const void* (*)()>(::dlsym(handle, entry));
    if (!api_of) throw Error(path, std::string("is not rrcf's module: it has no ") + entry, "reinstall rrcf");
    const void* api = api_of();
    const auto* header = static_cast<const PluginHeader*>(api);
    if (std::string(header->version) != kVersion || header->size != api_size)
        throw Error(path,
                    std::string("comes from another build of rrcf (") + header->version + ") than the binary (" +
                        kVersion + ")",
                    "reinstall rrcf, so that the binary and its modules come from one build");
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
