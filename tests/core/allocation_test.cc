// The per-frame path allocates nothing after the first frame: guide preparation, the velocity
// pass and the deformation reuse their buffers. Counted by replacing the global operator new
// in this test program.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "hair/deform.h"
#include "hair/velocity.h"
#include "patch_scene.h"

namespace {
std::atomic<long> g_allocations{0};
}

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void* operator new(std::size_t size, std::align_val_t align) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  const std::size_t a = static_cast<std::size_t>(align);
  if (void* p = std::aligned_alloc(a, (size + a - 1) / a * a)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size, std::align_val_t align) { return operator new(size, align); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace hair {
namespace {

/// Guides moved by a translation t, with v and accel.
CurveSet moved(const CurveSet& guides, float t) {
  CurveSet out = test::transformed(
      guides, Eigen::AngleAxisf(0.3f * t, Vec3f::UnitZ()).toRotationMatrix(), Vec3f(t, 0, 0));
  std::vector<float> v(3 * out.points_num(), 0.5f), a(3 * out.points_num(), 0.1f);
  out.point_attributes().add("v", AttrType::Float32, 3).set_values(std::move(v));
  out.point_attributes().add("accel", AttrType::Float32, 3).set_values(std::move(a));
  return out;
}

TEST(Allocation, NoneInTheFramePathAfterTheFirstFrame) {
  const CurveSet guides = test::patch_guides(6, 16, 4.0f, 3);
  const CurveSet groom = test::patch_groom(6, 3000, 24, 4.0f, 4);
  for (const DeformMode mode :
       {DeformMode::Translate, DeformMode::SwingPinned, DeformMode::SwingSlide}) {
    Params p;
    p.mode = mode;
    p.tightening = 0.5;
    const Capture capture = capture_guides(groom, guides, p);
    const GuideRest rest = prepare_guides_rest(guides, capture, p);
    const Binding binding = bind_groom(groom, capture, rest, p);
    const CurveSet frames[3] = {moved(guides, 0.1f), moved(guides, 0.2f), moved(guides, 0.3f)};
    GuideState state;
    MotionWorkspace ws;
    GuideMotion motion;
    std::vector<Vec3f> out(groom.points_num()), v(groom.points_num()), a(groom.points_num());
    long during = -1;
    long first = -1;
    for (int f = 0; f < 3; ++f) {
      const long before = g_allocations.load();
      prepare_guides_anim(rest, frames[f], p, state);
      compute_guide_motion(rest, frames[f], state, p, ws, motion);
      deform_groom({groom, capture, binding, rest, state, p, {}, &motion}, {out, v, a});
      if (f == 0) first = g_allocations.load() - before;
      if (f == 2) during = g_allocations.load() - before;
    }
    EXPECT_GT(first, 0) << "the counter must see the first frame's buffers being made";
    EXPECT_EQ(during, 0) << "allocations in the third frame, mode " << int(mode);
  }
}

}  // namespace
}  // namespace hair
