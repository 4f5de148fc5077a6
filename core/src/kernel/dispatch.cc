// The kernel's dispatch: which compiled copy runs (CPU detection and HAIR_SIMD), and the
// stores that bypass the caches.
#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string_view>
#if defined(__SSE__)
#include <xmmintrin.h>
#endif

#include "blend.h"

namespace hair::blend {

void fence_streamed() {
#if defined(__SSE__)
  _mm_sfence();
#endif
}

void stream_floats(const float* src, float* dst, std::size_t count) {
#if defined(__SSE__)
  // Up to the first line boundary and after the last one as ordinary stores (a partial line
  // written past the caches would be merged in memory), the lines between streamed.
  // (A float is 4-byte aligned, so the floats to the first line boundary are whole.)
  const std::size_t head =
      std::min(count, ((64 - reinterpret_cast<std::uintptr_t>(dst) % 64) % 64) / sizeof(float));
  std::memcpy(dst, src, head * sizeof(float));
  std::size_t i = head;
  for (; i + 16 <= count; i += 16) {
    for (int k = 0; k < 16; k += 4) _mm_stream_ps(dst + i + k, _mm_loadu_ps(src + i + k));
  }
  std::memcpy(dst + i, src + i, (count - i) * sizeof(float));
#else
  std::memcpy(dst, src, count * sizeof(float));
#endif
}

namespace {

/// The named compiled copy when this CPU (and its operating system) can run it, else null.
const Kernel* runnable(std::string_view name) {
  if (name == "generic") return &generic_kernel();
#if defined(__x86_64__) || defined(__i386__)
  if (name == "avx2" && avx2_kernel() != nullptr && __builtin_cpu_supports("avx2") &&
      __builtin_cpu_supports("fma")) {
    return avx2_kernel();
  }
  if (name == "avx512" && avx512_kernel() != nullptr && __builtin_cpu_supports("avx512f") &&
      __builtin_cpu_supports("fma")) {
    return avx512_kernel();
  }
#endif
  return nullptr;
}

/// HAIR_SIMD's choice when set and runnable (an unknown or unrunnable name falls back to the
/// widest copy), else the widest copy the CPU runs.
const Kernel* choose_kernel() {
  const char* forced = std::getenv("HAIR_SIMD");
  if (forced != nullptr) {
    if (const Kernel* k = runnable(forced)) return k;
  }
  for (const char* name : {"avx512", "avx2"}) {
    if (const Kernel* k = runnable(name)) return k;
  }
  return &generic_kernel();
}

std::atomic<const Kernel*>& chosen() {
  static std::atomic<const Kernel*> kernel{choose_kernel()};
  return kernel;
}

}  // namespace

const Kernel& kernel() { return *chosen().load(std::memory_order_relaxed); }

const char* kernel_name() { return kernel().name; }

bool use_kernel(std::string_view name) {
  const Kernel* k = name == "auto" ? choose_kernel() : runnable(name);
  if (k == nullptr) return false;
  chosen().store(k);
  return true;
}

}  // namespace hair::blend
