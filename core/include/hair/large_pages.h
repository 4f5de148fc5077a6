#pragma once

#include <cstddef>
#include <new>
#include <vector>

namespace hair {

/// Bytes of a large (transparent huge) page on x86-64 Linux.
inline constexpr std::size_t kLargePageBytes = std::size_t(2) << 20;

/// Allocates `bytes`: a block of at least kLargePageBytes starts on a large-page boundary and,
/// on Linux, is advised for transparent huge pages (madvise MADV_HUGEPAGE) before anything
/// touches it; a smaller block is an ordinary malloc. Throws std::bad_alloc.
void* allocate_large(std::size_t bytes);
/// Frees what allocate_large returned (nullptr is fine).
void free_large(void* block) noexcept;

/// A std::allocator for the per-frame arrays of every point (positions, v, accel): deform_groom
/// writes curves in its own visit order, scattered over the whole output, and on 4 KiB pages
/// almost every curve's write misses the TLB; on 2 MiB pages it hardly ever does. Where the
/// kernel grants no huge pages (THP "never") the memory is ordinary and nothing else changes.
template <typename T>
class LargePageAllocator {
 public:
  using value_type = T;

  LargePageAllocator() = default;
  template <typename U>
  LargePageAllocator(const LargePageAllocator<U>& /*other*/) noexcept {}

  T* allocate(std::size_t n) {
    if (n > std::size_t(-1) / sizeof(T)) throw std::bad_array_new_length();
    return static_cast<T*>(allocate_large(n * sizeof(T)));
  }
  void deallocate(T* p, std::size_t /*n*/) noexcept { free_large(p); }

  template <typename U>
  bool operator==(const LargePageAllocator<U>& /*other*/) const noexcept {
    return true;
  }
};

/// A vector whose storage is a large-page block once it reaches kLargePageBytes.
template <typename T>
using LargeVector = std::vector<T, LargePageAllocator<T>>;

}  // namespace hair
