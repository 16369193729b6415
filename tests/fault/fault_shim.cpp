/* A fault shim for the end-to-end tests, loaded with LD_PRELOAD: the Nth call
 * (counted from 1 in this process) of rename() or fsync() fails with EIO when
 * RRCF_FAIL_RENAME=N or RRCF_FAIL_FSYNC=N is set; every other call is the real
 * one. It stands in for a disk that fails part-way through a set of outputs. */
#include <dlfcn.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>

namespace {

bool failing(const char* variable, std::atomic<long>& calls) {
    const char* n = std::getenv(variable);
    const long call = ++calls;
    return n && std::atol(n) == call;
}

template <class F>
F real(const char* name) {
    return reinterpret_cast<F>(::dlsym(RTLD_NEXT, name));
}

}  // namespace

extern "C" int rename(const char* from, const char* to) {
    static std::atomic<long> calls{0};
    if (failing("RRCF_FAIL_RENAME", calls)) {
        errno = EIO;
        return -1;
    }
    return real<int (*)(const char*, const char*)>("rename")(from, to);
}

extern "C" int fsync(int fd) {
    static std::atomic<long> calls{0};
    if (failing("RRCF_FAIL_FSYNC", calls)) {
        errno = EIO;
        return -1;
    }
    return real<int (*)(int)>("fsync")(fd);
}
