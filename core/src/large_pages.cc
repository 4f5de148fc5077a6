#include "hair/large_pages.h"

#include <cstdlib>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace hair {

void* allocate_large(std::size_t bytes) {
  if (bytes < kLargePageBytes) {
    void* block = std::malloc(bytes > 0 ? bytes : 1);
    if (block == nullptr) throw std::bad_alloc();
    return block;
  }
  // aligned_alloc wants a multiple of the alignment; the rounding is under one large page.
  const std::size_t rounded = (bytes + kLargePageBytes - 1) / kLargePageBytes * kLargePageBytes;
  if (rounded < bytes) throw std::bad_alloc();
  void* block = std::aligned_alloc(kLargePageBytes, rounded);
  if (block == nullptr) throw std::bad_alloc();
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  // Advice only: refused (THP off, an old kernel), the block stays on ordinary pages.
  (void)madvise(block, rounded, MADV_HUGEPAGE);
#endif
  return block;
}

void free_large(void* block) noexcept { std::free(block); }

}  // namespace hair
