#pragma once
/// @file
/// An allocator for large, freshly written buffers (a run's recorded
/// trajectory): allocations of at least 512 KiB are rounded up to whole 2 MiB
/// pages, aligned to them, and marked for transparent huge pages where Linux
/// offers them (madvise MADV_HUGEPAGE). Writing a fresh buffer then costs one
/// page fault per 2 MiB instead of one per 4 KiB; on a virtual machine a 4 KiB
/// fault can cost 10-15 us (bench/RESULTS.md, issue 17), i.e. 3-4 ms per MiB.
/// Smaller allocations use operator new. Stateless: any two compare equal.

#include <cstddef>
#include <new>

namespace contrail {

namespace detail {
void* large_buffer_allocate(std::size_t bytes);
void large_buffer_deallocate(void* p, std::size_t bytes) noexcept;
}  // namespace detail

template <class T>
struct LargeBufferAllocator {
  using value_type = T;
  LargeBufferAllocator() = default;
  template <class U>
  LargeBufferAllocator(const LargeBufferAllocator<U>&) noexcept {}
  T* allocate(std::size_t n) {
    if (n > static_cast<std::size_t>(-1) / sizeof(T)) throw std::bad_array_new_length();
    return static_cast<T*>(detail::large_buffer_allocate(n * sizeof(T)));
  }
  void deallocate(T* p, std::size_t n) noexcept { detail::large_buffer_deallocate(p, n * sizeof(T)); }
  template <class U>
  bool operator==(const LargeBufferAllocator<U>&) const noexcept {
    return true;
  }
};

}  // namespace contrail
