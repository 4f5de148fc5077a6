// The per-frame path allocates nothing after the first frame: guide preparation, the velocity
// pass and the deformation reuse their buffers. Counted by replacing the global operator new
// in this test program, which can also be told to fail one allocation (out of memory).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "hair/deform.h"
#include "hair/velocity.h"
#include "patch_scene.h"

namespace {
std::atomic<long> g_allocations{0};
/// When positive, the allocation with this number (g_allocations after it is counted) fails.
std::atomic<long> g_fail_at{0};
}  // namespace

void* operator new(std::size_t size) {
  if (g_allocations.fetch_add(1, std::memory_order_relaxed) + 1 == g_fail_at.load()) {
    throw std::bad_alloc();
  }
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

TEST(Allocation, CopiesThatRunOutOfMemoryThrowBadAlloc) {
  // A curve set with an attribute of every type on every domain; its copy fails at each of its
  // allocations in turn. Each failure must be a std::bad_alloc, with the source unchanged.
  CurveSet curves = test::patch_groom(2, 40, 6, 1.0f, 1);
  const auto n = curves.points_num();
  curves.point_attributes()
      .add("f", AttrType::Float32, 3)
      .set_values(std::vector<float>(3 * n, 0.5f));
  curves.point_attributes().add("d", AttrType::Float64, 1).set_values(std::vector<double>(n, 0.25));
  curves.curve_attributes()
      .add("i", AttrType::Int32, 1)
      .set_values(std::vector<std::int32_t>(curves.curves_num(), 7));
  curves.curve_attributes()
      .add("l", AttrType::Int64, 2)
      .set_values(std::vector<std::int64_t>(2 * curves.curves_num(), 9));
  curves.curve_attributes()
      .add("s", AttrType::String, 1)
      .set_values(std::vector<std::string>(curves.curves_num(),
                                           "a string too long for the small-string buffer"));
  curves.detail_attributes()
      .add("arr", AttrType::Float32, 1, true)
      .set_arrays<float>({0, 3}, {1.0f, 2.0f, 3.0f});

  const long before = g_allocations.load();
  const CurveSet reference = curves;
  const long allocations = g_allocations.load() - before;
  ASSERT_GT(allocations, 10);
  for (long k = 1; k <= allocations; ++k) {
    g_fail_at.store(g_allocations.load() + k);
    bool threw = false;
    try {
      const CurveSet copy = curves;
    } catch (const std::bad_alloc&) {
      threw = true;
    }
    g_fail_at.store(0);
    EXPECT_TRUE(threw) << "allocation " << k << " of " << allocations << " failed silently";
  }
  EXPECT_TRUE(
      curves.point_attributes().find("f")->same_values(*reference.point_attributes().find("f")));
  EXPECT_TRUE(
      curves.curve_attributes().find("s")->same_values(*reference.curve_attributes().find("s")));
}

}  // namespace
}  // namespace hair
