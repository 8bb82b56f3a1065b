#include "contrail/core/large_buffer.hpp"

#include <cstdlib>
#include <new>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace contrail::detail {

namespace {
constexpr std::size_t kLarge = 512 * 1024;
constexpr std::size_t kHugePage = 2 * 1024 * 1024;
std::size_t rounded(std::size_t bytes) { return (bytes + kHugePage - 1) / kHugePage * kHugePage; }
}  // namespace

void* large_buffer_allocate(std::size_t bytes) {
  if (bytes < kLarge) return ::operator new(bytes);
  void* p = std::aligned_alloc(kHugePage, rounded(bytes));
  if (!p) throw std::bad_alloc();
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  ::madvise(p, rounded(bytes), MADV_HUGEPAGE);  // advice only: ignored where THP is off
#endif
  return p;
}

void large_buffer_deallocate(void* p, std::size_t bytes) noexcept {
  if (bytes < kLarge)
    ::operator delete(p);
  else
    std::free(p);
}

}  // namespace contrail::detail
