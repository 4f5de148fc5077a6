// Private to hair::core: the one parallel primitive. Work is split over [0, size) in chunks of
// at least `grain`; each index is handled exactly once, so loops that write disjoint outputs are
// deterministic for any thread count. The thread count is the caller's TBB arena (apps use
// tbb::global_control); set_serial(true) forces the calling thread to do everything.
#pragma once

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <atomic>

namespace hair {

/// Whether parallel_for runs serially on the calling thread (for debugging and for tests that
/// compare serial and parallel results).
inline std::atomic<bool>& parallel_serial_flag() {
  static std::atomic<bool> serial{false};
  return serial;
}

template <class Fn>
void parallel_for(int size, int grain, const Fn& fn) {
  if (size <= 0) return;
  if (parallel_serial_flag().load(std::memory_order_relaxed) || size <= grain) {
    fn(0, size);
    return;
  }
  tbb::parallel_for(tbb::blocked_range<int>(0, size, grain),
                    [&](const tbb::blocked_range<int>& r) { fn(r.begin(), r.end()); });
}

}  // namespace hair
