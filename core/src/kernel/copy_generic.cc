// The kernel's copy with one float per lane, for any CPU (blend_kernel.h, chain_kernel.h).
#include "blend.h"

#include <algorithm>
#include <cstdint>
#include <cstring>

namespace hair::blend {
namespace {
#include "blend_kernel.h"
#include "chain_kernel.h"
}  // namespace

const Kernel& generic_kernel() {
  static const Kernel k{&blend_displace_variant<F1>, &transport_variant<F1>, &chain_variant<F1>,
                        "generic"};
  return k;
}

}  // namespace hair::blend
