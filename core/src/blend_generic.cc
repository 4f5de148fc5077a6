// The blend kernel with one float per lane, for any CPU (see blend_kernel.h).
#include "blend.h"

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <string_view>

namespace hair::blend {
namespace {
#include "blend_kernel.h"
}  // namespace

void blend_displace_generic(const Guides& g, const Curve& c, float* work, bool rotation, bool motion) {
  blend_displace_variant<F1>(g, c, work, rotation, motion);
}

namespace {

Kernel choose_kernel() {
  const char* forced = std::getenv("HAIR_SIMD");
  const bool generic = forced != nullptr && std::strcmp(forced, "generic") == 0;
#if defined(__x86_64__) || defined(__i386__)
  if (!generic && avx2_kernel() != nullptr && __builtin_cpu_supports("avx2")) return avx2_kernel();
#else
  (void)generic;
#endif
  return &blend_displace_generic;
}

std::atomic<Kernel>& chosen() {
  static std::atomic<Kernel> kernel{choose_kernel()};
  return kernel;
}

}  // namespace

Kernel kernel() { return chosen().load(std::memory_order_relaxed); }

const char* kernel_name() { return kernel() == &blend_displace_generic ? "generic" : "avx2"; }

bool use_kernel(std::string_view name) {
  if (name == "generic") {
    chosen().store(&blend_displace_generic);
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
