// The kernel's copy with sixteen floats per lane (blend_kernel.h, chain_kernel.h). Compiled
// with -mavx512f on x86-64 (contraction off: only the kernel's own fused multiply-adds);
// elsewhere not compiled in.
// Follow-the-leader runs eight curves side by side as in the AVX2 copy. Its blend leaves the
// motion sums as rows, and its transport reads them so (kMotionRows).
#include "blend.h"

#if defined(__AVX512F__)
#include <immintrin.h>

#include <cstdint>

namespace hair::blend {
namespace {
#include "blend_kernel.h"
#include "chain_kernel.h"

}  // namespace

const Kernel* avx512_kernel() {
  static const Kernel k{&blend_displace_variant<F16>, &transport_variant<F16>, &chain_variant<F8>,
                        "avx512", true};
  return &k;
}

}  // namespace hair::blend
#else
namespace hair::blend {
const Kernel* avx512_kernel() { return nullptr; }
}  // namespace hair::blend
#endif
