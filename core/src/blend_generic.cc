// The blend kernel with one float per lane, for any CPU (see blend_kernel.h).
#include "blend.h"

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <string_view>
#if defined(__SSE__)
#include <xmmintrin.h>
#endif

namespace hair::blend {
namespace {
#include "blend_kernel.h"
}  // namespace

void fence_streamed() {
#if defined(__SSE__)
  _mm_sfence();
#endif
}

const Kernel& generic_kernel() {
  static const Kernel k{&blend_displace_variant<F1>, &transport_variant<F1>, &chain_variant<F1>, "generic"};
  return k;
}

namespace {

const Kernel* choose_kernel() {
  const char* forced = std::getenv("HAIR_SIMD");
  const bool generic = forced != nullptr && std::strcmp(forced, "generic") == 0;
#if defined(__x86_64__) || defined(__i386__)
  if (!generic && avx2_kernel() != nullptr && __builtin_cpu_supports("avx2")) return avx2_kernel();
#else
  (void)generic;
#endif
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
  if (name == "generic") {
    chosen().store(&generic_kernel());
    return true;
  }
  if (name == "avx2") {
#if defined(__x86_64__) || defined(__i386__)
    if (avx2_kernel() != nullptr && __builtin_cpu_supports("avx2")) {
      chosen().store(avx2_kernel());
      return true;
    }
#endif
    return false;
  }
  if (name == "auto") {
    chosen().store(choose_kernel());
    return true;
  }
  return false;
}

}  // namespace hair::blend
