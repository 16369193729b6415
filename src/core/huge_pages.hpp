#pragma once
// An allocator for arrays over a large space: blocks of 2 MiB or more are
// mapped in transparent huge pages where the kernel allows, so that their first
// touch costs one page fault per 2 MiB instead of one per 4 KiB (for 10^9
// states, most of a second; in a VM, more). Smaller blocks come from
// std::allocator. Throws std::bad_alloc when the mapping fails.
#include <sys/mman.h>

#include <cstddef>
#include <memory>
#include <new>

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
}  // namespace rrcf
