// The kernel's copy with eight floats per lane (blend_kernel.h, chain_kernel.h). Compiled with
// -mavx2 -mfma on x86-64 (contraction off: only the kernel's own fused multiply-adds);
// elsewhere it is not compiled in.
#include "blend.h"

#if defined(__AVX2__)
#include <immintrin.h>

#include <cstdint>

namespace hair::blend {
namespace {
#include "blend_kernel.h"
#include "chain_kernel.h"

}  // namespace

const Kernel* avx2_kernel() {
  static const Kernel k{
      &blend_displace_variant<F8>, &transport_variant<F8>, &chain_variant<F8>, "avx2", false, true};
  return &k;
}

}  // namespace hair::blend
#else
namespace hair::blend {
const Kernel* avx2_kernel() { return nullptr; }
}  // namespace hair::blend
#endif
