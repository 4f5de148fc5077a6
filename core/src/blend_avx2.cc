// The blend kernel with eight floats per lane (see blend_kernel.h). Compiled with -mavx2 on
// x86-64 (and nothing that would allow fused multiply-adds); elsewhere it is not compiled in.
#include "blend.h"

#if defined(__AVX2__)
#include <immintrin.h>

namespace hair::blend {
namespace {
#include "blend_kernel.h"

void blend_displace_avx2(const Guides& g, const Curve& c, float* work, bool rotation, bool motion) {
  blend_displace_variant<F8>(g, c, work, rotation, motion);
}

}  // namespace

Kernel avx2_kernel() { return &blend_displace_avx2; }

}  // namespace hair::blend
#else
namespace hair::blend {
Kernel avx2_kernel() { return nullptr; }
}  // namespace hair::blend
#endif
