/// \file
/// Storage aligned to cache lines, for the buffers the blend kernels read and write a vector
/// at a time: a 64-byte vector load from a line-aligned row never spans two lines.
#pragma once

#include <cstddef>
#include <cstdlib>
#include <new>
#include <vector>

namespace hair {

/// Allocates on 64-byte boundaries (whole lines).
template <typename T>
struct LineAllocator {
  using value_type = T;
  static constexpr std::size_t kLine = 64;

  LineAllocator() = default;
  template <typename U>
  LineAllocator(const LineAllocator<U>& /*other*/) {}

  T* allocate(std::size_t n) {
    // std::aligned_alloc wants a size that is a multiple of the alignment.
    const std::size_t bytes = (n * sizeof(T) + kLine - 1) / kLine * kLine;
    void* p = std::aligned_alloc(kLine, bytes == 0 ? kLine : bytes);
    if (p == nullptr) throw std::bad_alloc();
    return static_cast<T*>(p);
  }
  void deallocate(T* p, std::size_t /*n*/) { std::free(p); }

  template <typename U>
  bool operator==(const LineAllocator<U>& /*other*/) const {
    return true;
  }
};

/// A std::vector whose data starts on a cache line.
template <typename T>
using LineVector = std::vector<T, LineAllocator<T>>;

}  // namespace hair
