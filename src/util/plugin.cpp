#include "util/plugin.hpp"

#include <dlfcn.h>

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
std::vector<fs::path> places_of(const std::string& file) {
    std::error_code ec;
    const fs::path binary = fs::read_symlink("/proc/self/exe", ec);
    const fs::path dir = ec ? fs::current_path(ec) : binary.parent_path();
    return {dir / "lib" / "rrcf" / file, (dir / ".." / "lib" / "rrcf" / file).lexically_normal()};
}

const void* open_plugin(const std::string& name, const char* entry, const std::string& what, std::size_t api_size) {
    const std::vector<fs::path> places = places_of(name + ".so");
    std::error_code ec;
    const auto found = std::find_if(places.begin(), places.end(), [&](const fs::path& p) { return fs::exists(p, ec); });
    if (found == places.end())
        throw Error(places.front().string(),
                    "not found (nor " + places.back().string() + "): " + what + " need this module of rrcf",
                    "rebuild rrcf (make), or reinstall it with its lib/rrcf directory");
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
