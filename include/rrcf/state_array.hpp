#pragma once
// StateArray<T>: an array over the state index of a large space. Blocks of
// 2 MiB or more are mapped in transparent huge pages where the kernel allows,
// so that their first touch costs one page fault per 2 MiB instead of one per
// 4 KiB (for 10^9 states, most of a second; in a VM, more). Smaller blocks come
// from std::allocator. Allocation throws std::bad_alloc when the mapping fails.
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <new>
#include <type_traits>
#include <vector>

namespace rrcf {

template <class T>
struct HugePageAllocator {
    using value_type = T;
    static constexpr std::size_t kHuge = std::size_t{1} << 21;
    HugePageAllocator() = default;
    template <class U>
    HugePageAllocator(const HugePageAllocator<U>&) {}
    T* allocate(std::size_t n) {
        const std::size_t bytes = n * sizeof(T);
        if (bytes < kHuge) return std::allocator<T>().allocate(n);
        void* p = ::mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
        if (p == MAP_FAILED) throw std::bad_alloc();
        ::madvise(p, bytes, MADV_HUGEPAGE);  // advice: without THP it is ignored
        return static_cast<T*>(p);
    }
    void deallocate(T* p, std::size_t n) {
        if (n * sizeof(T) < kHuge) return std::allocator<T>().deallocate(p, n);
        ::munmap(p, n * sizeof(T));
    }
    template <class U>
    bool operator==(const HugePageAllocator<U>&) const {
        return true;
    }
};

template <class T>
using StateArray = std::vector<T, HugePageAllocator<T>>;

// For an array read once from the front: hands the pages wholly inside its
// first `count` elements back to the kernel, so that the process' memory falls
// as the array is read. Those elements read as zero bytes afterwards; the rest
// are untouched (madvise rounds the length up to a page, so the end is rounded
// down to one, of the kernel's size: 4 KiB on x86, 16 or 64 KiB on some arm64).
// Arrays below 2 MiB came from std::allocator (the allocator decides by the
// size it was asked, which a vector's capacity is) and are left as they are.
template <class T>
void release_front(StateArray<T>& array, std::size_t count) {
    static_assert(std::is_trivially_copyable_v<T>);
    if (array.capacity() * sizeof(T) < HugePageAllocator<T>::kHuge) return;
    static const auto page = static_cast<std::uintptr_t>(::sysconf(_SC_PAGESIZE));
    const auto begin = reinterpret_cast<std::uintptr_t>(array.data());  // mmap's: page-aligned
    const std::uintptr_t end = (begin + std::min(count, array.size()) * sizeof(T)) & ~(page - 1);
    if (end > begin) ::madvise(array.data(), end - begin, MADV_DONTNEED);
}

}  // namespace rrcf
