#include "hair/velocity.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <functional>
#include <numbers>

#include "hair/deform.h"
#include "hair/node.h"
#include "hair/scene/demo_scene.h"
#include "patch_scene.h"

namespace hair {
namespace {

/// The patch guides spun rigidly about the z axis through `centre` by angle w t, with the
/// analytic v = w x r and, optionally, accel = w x (w x r).
CurveSet spun(const CurveSet& rest, const Vec3f& centre, float omega, float t, bool with_accel) {
  const Eigen::Matrix3f r = Eigen::AngleAxisf(omega * t, Vec3f::UnitZ()).toRotationMatrix();
  CurveSet out = test::transformed(rest, r, centre - r * centre);
  const Vec3f w(0, 0, omega);
  std::vector<float> v, a;
  for (const Vec3f& p : out.positions()) {
    const Vec3f arm = p - centre;
    const Vec3f vel = w.cross(arm);
    const Vec3f acc = w.cross(vel);
    v.insert(v.end(), {vel.x(), vel.y(), vel.z()});
    a.insert(a.end(), {acc.x(), acc.y(), acc.z()});
  }
  out.point_attributes().add("v", AttrType::Float32, 3).set_values(std::move(v));
  if (with_accel)
    out.point_attributes().add("accel", AttrType::Float32, 3).set_values(std::move(a));
  return out;
}

struct VelocityRun {
  std::vector<Vec3f> positions, velocity, acceleration;
  VelocityMode mode;
};

VelocityRun run(const CurveSet& groom, const CurveSet& guides, const CurveSet& anim,
                const Params& p) {
  const Capture capture = capture_guides(groom, guides, p);
  const GuideRest rest = prepare_guides_rest(guides, capture, p);
  const Binding binding = bind_groom(groom, capture, rest, p);
  GuideState state;
  prepare_guides_anim(rest, anim, p, state);
  MotionWorkspace ws;
  GuideMotion motion;
  compute_guide_motion(rest, anim, state, p, ws, motion);
  VelocityRun out;
  out.mode = motion.mode;
  out.positions.resize(groom.points_num());
  out.velocity.resize(groom.points_num());
  out.acceleration.resize(groom.points_num());
  deform_groom({groom, capture, binding, rest, state, p, {}, &motion},
               {out.positions, out.velocity, out.acceleration});
  return out;
}

/// Largest |a - b| over the largest |b|.
double relative_error(std::span<const Vec3f> a, std::span<const Vec3f> b) {
  double worst = 0.0, scale = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    worst = std::max(worst, double((a[i] - b[i]).norm()));
    scale = std::max(scale, double(b[i].norm()));
  }
  return worst / scale;
}

// SPEC §6: with the per-frame angle phi = |w| h, the centred reconstruction gets w to phi^2 / 6
// relative, the backward one to phi. Both are checked at a fast spin (phi = 0.083) against those
// bounds, and at a slow one (phi = 0.021, phi^2 / 6 = 7e-5) against the absolute 1e-4 / 1e-3.
TEST(Velocity, RigidSpinMatchesTheAnalyticMotion) {
  const CurveSet guides = test::patch_guides(6, 16, 4.0f, 5);
  const CurveSet groom = test::patch_groom(6, 300, 20, 4.0f, 6);
  const Vec3f centre(2.5f, 2.5f, 0.0f);
  Params p;
  p.fps = 24.0;
  for (const float omega : {2.0f, 0.5f}) {
    const double phi = omega / p.fps;
    for (const bool centred : {true, false}) {
      SCOPED_TRACE(std::string(centred ? "centred" : "backward") + ", omega " +
                   std::to_string(omega));
      const VelocityRun r = run(groom, guides, spun(guides, centre, omega, 0.3f, centred), p);
      ASSERT_EQ(r.mode, centred ? VelocityMode::Centred : VelocityMode::Backward);
      std::vector<Vec3f> v_expected, a_expected;
      const Vec3f w(0, 0, omega);
      for (const Vec3f& x : r.positions) {
        v_expected.push_back(w.cross(x - centre));
        a_expected.push_back(w.cross(w.cross(x - centre)));
      }
      const double v_error = relative_error(r.velocity, v_expected);
      std::printf("  omega %.1f (phi %.4f) %s: relative v error %.3g\n", omega, phi,
                  centred ? "centred" : "backward", v_error);
      if (centred) {
        const double a_error = relative_error(r.acceleration, a_expected);
        std::printf("  omega %.1f (phi %.4f) centred: relative accel error %.3g\n", omega, phi,
                    a_error);
        EXPECT_LT(v_error, phi * phi / 6.0);
        if (phi * phi / 6.0 < 1e-4) {
          EXPECT_LT(v_error, 1e-4);
          EXPECT_LT(a_error, 1e-3);
        }
      } else {
        // Backward: the frame at t - h comes from x - h v, which moves every point along its
        // tangent instead of its circle. The root's best-fit rotation is atan(phi) instead of
        // phi (relative error ~ phi^2 / 3), but the reconstructed guide is also sheared: its
        // points are displaced by h |v| phi / 2 ~ phi^2 r / 2 off the rotated guide, which tilts
        // the frames along it by O(phi) relative to the rotation per frame. The error is
        // therefore first order, |dv| / |v| <= c phi with c < 1: the SPEC's bound phi.
        EXPECT_LT(v_error, phi);
      }
    }
  }
}

// SPEC §6, velocity_source = frames: the parabola through three frames is exact for motion of
// constant acceleration, wherever in the three the frame is.
TEST(Velocity, FromPositionsIsExactForConstantAcceleration) {
  const Vec3d x0(1.0, -2.0, 0.5), v0(0.3, 2.0, -1.0), a(-9.81, 0.5, 2.0);
  const double h = 1.0 / 24.0;
  const auto at_time = [&](double t) {
    return Vec3f((x0 + v0 * t + 0.5 * a * t * t).cast<float>());
  };
  const std::vector<Vec3f> p0{at_time(0.0)}, p1{at_time(h)}, p2{at_time(2 * h)};
  for (int at = 0; at < 3; ++at) {
    std::vector<Vec3f> v(1), accel(1);
    motion_from_positions(p0, p1, p2, at, h, v, accel);
    const Vec3d expected_v = v0 + a * (at * h);
    EXPECT_LT((v[0].cast<double>() - expected_v).norm(), 2e-4 * expected_v.norm()) << at;
    EXPECT_LT((accel[0].cast<double>() - a).norm(), 2e-2 * a.norm())
        << at;  // float positions / h^2
  }
  std::vector<Vec3f> v(1), accel(1);
  motion_from_positions(p0, p1, {}, 1, h, v, accel);  // two frames: the chord, no acceleration
  EXPECT_LT((v[0] - (p1[0] - p0[0]) / float(h)).norm(), 1e-5f);
  EXPECT_EQ(accel[0], Vec3f::Zero());
}

// The guides of a rigid spin at t - h, t, t + h, with v and accel from their positions alone
// (no attributes): centred inside the shot the neighbouring guides are reproduced, so w is the
// spin's and v = v_B + w x r is off by the chord's phi^2 / 6; one-sided at a shot's end the
// error stays second order (bound phi^2).
TEST(Velocity, FromFramesOfARigidSpinMatchesTheAnalyticMotion) {
  const CurveSet guides = test::patch_guides(6, 16, 4.0f, 5);
  const CurveSet groom = test::patch_groom(6, 300, 20, 4.0f, 6);
  const Vec3f centre(2.5f, 2.5f, 0.0f);
  Params p;
  p.fps = 24.0;
  const double h = 1.0 / p.fps;
  for (const float omega : {2.0f, 0.5f}) {
    const double phi = omega * h;
    const auto positions = [&](int k) {
      const CurveSet g = spun(guides, centre, omega, float(0.3 + k * h), false);
      return std::vector<Vec3f>(g.positions().begin(), g.positions().end());
    };
    const std::vector<Vec3f> p0 = positions(0), p1 = positions(1), p2 = positions(2);
    for (int at = 0; at < 3; ++at) {
      SCOPED_TRACE("omega " + std::to_string(omega) + ", frame " + std::to_string(at) + " of 3");
      CurveSet anim = spun(guides, centre, omega, float(0.3 + at * h), false);
      anim.point_attributes().remove("v");
      std::vector<Vec3f> v(p0.size()), accel(p0.size());
      motion_from_positions(p0, p1, p2, at, h, v, accel);
      const auto flat = [](const std::vector<Vec3f>& x) {
        std::vector<float> out;
        for (const Vec3f& e : x) out.insert(out.end(), {e.x(), e.y(), e.z()});
        return out;
      };
      anim.point_attributes().add("v", AttrType::Float32, 3).set_values(flat(v));
      anim.point_attributes().add("accel", AttrType::Float32, 3).set_values(flat(accel));
      const VelocityRun r = run(groom, guides, anim, p);
      ASSERT_EQ(r.mode, VelocityMode::Centred);
      std::vector<Vec3f> v_expected;
      const Vec3f w(0, 0, omega);
      for (const Vec3f& x : r.positions) v_expected.push_back(w.cross(x - centre));
      const double v_error = relative_error(r.velocity, v_expected);
      std::printf("  omega %.1f (phi %.4f) frame %d of 3: relative v error %.3g\n", omega, phi, at,
                  v_error);
      EXPECT_LT(v_error, at == 1 ? phi * phi / 6.0 + 1e-5 : phi * phi);
    }
  }
}

TEST(Velocity, TranslateUsesTheBlendedGuideVelocity) {
  const CurveSet guides = test::patch_guides(5, 12, 3.0f, 2);
  const CurveSet groom = test::patch_groom(5, 200, 16, 3.0f, 3);
  Params p;
  p.mode = DeformMode::Translate;
  CurveSet anim = spun(guides, Vec3f(2, 2, 0), 1.5f, 0.2f, true);
  const VelocityRun r = run(groom, guides, anim, p);
  // Expected: the blend of the guides' v at the same parameters, with the same weights.
  const Capture capture = capture_guides(groom, guides, p);
  const GuideRest rest = prepare_guides_rest(guides, capture, p);
  const Binding binding = bind_groom(groom, capture, rest, p);
  const auto v = anim.point_attributes().find("v")->values<float>();
  for (int c = 0; c < groom.curves_num(); ++c) {
    const auto ids = capture.guides_of(c);
    const auto weights = capture.weights_of(c);
    for (const int j : groom.points(c)) {
      Vec3f expected = Vec3f::Zero();
      for (std::size_t i = 0; i < ids.size(); ++i) {
        const IndexRange gp = rest.points(ids[i]);
        const float u = binding.arc_lengths(c)[j - groom.points(c).start] / rest.length[ids[i]];
        if (u >= 1.0f) {  // past the tip v also has w x d: covered by the spin test
          expected = Vec3f::Constant(NAN);
          break;
        }
        const float* us = rest.u.data() + gp.start;
        int k = static_cast<int>(std::upper_bound(us, us + gp.size, u) - us) - 1;
        k = std::clamp(k, 0, gp.size - 2);
        const float f = (u - us[k]) / (us[k + 1] - us[k]);
        const int a = gp.start + k;
        const Vec3f va(v[3 * a], v[3 * a + 1], v[3 * a + 2]);
        const Vec3f vb(v[3 * a + 3], v[3 * a + 4], v[3 * a + 5]);
        expected += weights[i] * (va + f * (vb - va));
      }
      if (!expected.allFinite()) continue;  // extension readings are covered by the spin test
      EXPECT_LT((r.velocity[j] - expected).norm(), 1e-5f * (1.0f + expected.norm()))
          << "curve " << c;
    }
  }
}

TEST(Velocity, NoVOnTheGuidesMeansNoVelocity) {
  const CurveSet guides = test::patch_guides(3, 8, 2.0f, 2);
  const CurveSet groom = test::patch_groom(3, 20, 8, 2.0f, 3);
  const VelocityRun r = run(groom, guides, guides, Params());
  EXPECT_EQ(r.mode, VelocityMode::None);
}

// SPEC §6: a frame rotation above pi - 0.1 over the reconstruction's interval may alias and is
// warned about. With v and accel the centred differences of a trail (the guides spun by phi
// per frame), the reconstruction gives the trail's own states, 2 phi apart.
TEST(Velocity, AFrameRotationNearAHalfTurnIsWarned) {
  const CurveSet guides = test::patch_guides(3, 8, 2.0f, 2);
  const CurveSet groom = test::patch_groom(3, 40, 8, 2.0f, 3);
  const NodeSetup setup = setup_node(groom, guides, nullptr, Params());
  const double h = 1.0 / 24.0;
  const auto warned = [&](float phi) {
    const Vec3f centre(1, 1, 0);
    const auto at = [&](float angle) {
      return test::transformed(guides, Eigen::AngleAxisf(angle, Vec3f::UnitZ()).toRotationMatrix(),
                               centre - Eigen::AngleAxisf(angle, Vec3f::UnitZ()) * centre);
    };
    CurveSet now = at(0.0f);
    const CurveSet before = at(-phi), after = at(phi);
    std::vector<float> v, a;
    for (int i = 0; i < now.points_num(); ++i) {
      const Vec3f x = now.positions()[i], xm = before.positions()[i], xp = after.positions()[i];
      const Vec3f vi = (xp - xm) / float(2 * h);
      const Vec3f ai = (xp - 2.0f * x + xm) / float(h * h);
      v.insert(v.end(), {vi.x(), vi.y(), vi.z()});
      a.insert(a.end(), {ai.x(), ai.y(), ai.z()});
    }
    now.point_attributes().add("v", AttrType::Float32, 3).set_values(std::move(v));
    now.point_attributes().add("accel", AttrType::Float32, 3).set_values(std::move(a));
    FrameWorkspace ws;
    FrameResult r;
    cook_frame(setup, groom, guides, now, nullptr, {}, ws, r);
    return std::any_of(r.warnings.begin(), r.warnings.end(), [](const std::string& w) {
      return w.find("pi - 0.1") != std::string::npos;
    });
  };
  EXPECT_TRUE(warned(1.56f)) << "2 phi = 3.12 rad over the interval";
  EXPECT_FALSE(warned(1.45f)) << "2 phi = 2.90 rad";
}

// What the node decides about a sequence (SPEC §6), the same for every program that cooks:
// without v a warning on the first frame only; output 2 gets v = 0 exactly when output 1 has
// v; a sequence whose guides gain or lose v is refused.
TEST(Velocity, TheNodeKeepsOneReconstructionPerSequence) {
  const CurveSet guides = test::patch_guides(3, 8, 2.0f, 2);
  const CurveSet groom = test::patch_groom(3, 60, 8, 2.0f, 3);
  Params p;
  p.radius_mode = RadiusMode::Explicit;
  p.radius = 0.2;  // small: some curves stay uncaptured (output 2)
  p.radius_scale_relaxed = p.radius_scale;
  const NodeSetup setup = setup_node(groom, guides, nullptr, p);
  ASSERT_GT(setup.uncaptured_output.curves_num(), 0);
  ASSERT_GT(setup.deformed_template.curves_num(), 0);
  const CurveSet moving = spun(guides, Vec3f::Zero(), 0.5f, 0.1f, true);
  const auto has_v_warning = [](const FrameResult& r) {
    return std::any_of(r.warnings.begin(), r.warnings.end(),
                       [](const std::string& w) { return w.find("no 'v'") != std::string::npos; });
  };
  {
    FrameWorkspace ws;
    FrameResult r;
    cook_frame(setup, groom, guides, guides, nullptr, {}, ws, r);
    EXPECT_TRUE(has_v_warning(r));
    EXPECT_FALSE(r.uncaptured.point_attributes().contains("v"));
    EXPECT_EQ(r.uncaptured.curves_num(), setup.uncaptured_output.curves_num());
    cook_frame(setup, groom, guides, guides, nullptr, {}, ws, r);
    EXPECT_FALSE(has_v_warning(r)) << "warned again on the second frame";
    try {
      cook_frame(setup, groom, guides, moving, nullptr, {}, ws, r);
      ADD_FAILURE() << "a sequence that gains v must be refused";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("changes to 'centred'"), std::string::npos) << e.what();
    }
  }
  {
    FrameWorkspace ws;
    FrameResult r;
    cook_frame(setup, groom, guides, moving, nullptr, {}, ws, r);
    EXPECT_FALSE(has_v_warning(r));
    ASSERT_TRUE(r.deformed.point_attributes().contains("v"));
    const Attribute* v = r.uncaptured.point_attributes().find("v");
    ASSERT_NE(v, nullptr);
    EXPECT_EQ(v->qualifier(), "vector");
    for (const float x : v->values<float>()) EXPECT_EQ(x, 0.0f);
    EXPECT_THROW(cook_frame(setup, groom, guides, guides, nullptr, {}, ws, r), InputError);
  }
}

/// Compares the transferred v of frame 3 of the demo animation with the centred difference of
/// the positions our own deformer gives at frames 2 and 4; returns {RMS, max} relative error.
std::pair<double, double> demo_velocity_error(const scene::DemoScene& s, Params p) {
  p.fps = s.fps;
  const NodeSetup setup = setup_node(s.groom, s.guides_rest, nullptr, p);
  FrameWorkspace ws;
  FrameResult results[3];
  for (int f = 0; f < 3; ++f) {
    cook_frame(setup, s.groom, s.guides_rest, s.guides_anim[f + 1], nullptr, {}, ws, results[f]);
  }
  EXPECT_EQ(results[1].velocity, VelocityMode::Centred);
  const auto p_prev = results[0].deformed.positions();
  const auto p_next = results[2].deformed.positions();
  const auto v = results[1].deformed.point_attributes().find("v")->values<float>();
  double sum2 = 0.0, ref2 = 0.0, worst = 0.0, scale = 0.0;
  for (std::size_t i = 0; i < p_prev.size(); ++i) {
    const Vec3f fd = (p_next[i] - p_prev[i]) * float(p.fps / 2.0);
    const Vec3f vi(v[3 * i], v[3 * i + 1], v[3 * i + 2]);
    sum2 += (vi - fd).squaredNorm();
    ref2 += fd.squaredNorm();
    worst = std::max(worst, double((vi - fd).norm()));
    scale = std::max(scale, double(fd.norm()));
  }
  return {std::sqrt(sum2 / ref2), worst / scale};
}

// The demo's guides carry v and accel from their own simulation trail, so the reconstruction of
// t +- h is exact and what remains is the transport model itself. Two things are left out of v
// by design (SPEC §3, §6): the re-fit of the polynomial extension from frame to frame (the
// extension is carried rigidly from the tip), and the sliding of length preservation.
TEST(Velocity, AgreesWithFiniteDifferencesOfTheDemoAnimation) {
  scene::DemoSceneOptions o;
  o.curves = 4000;
  o.guides = 60;
  o.frames = 5;
  const scene::DemoScene s = scene::make_demo_scene(o);
  Params rigid;  // no re-fit, no sliding: v must match the difference quotient closely
  rigid.mode = DeformMode::SwingPinned;
  rigid.extrapolation = Extrapolation::Linear;
  const auto [rigid_rms, rigid_max] = demo_velocity_error(s, rigid);
  const auto [default_rms, default_max] = demo_velocity_error(s, Params());
  std::printf(
      "  demo frame 3, v vs centred difference of deformed positions (%d curves):\n"
      "    swing_pinned, linear extension: RMS relative %.4f, max relative %.4f\n"
      "    defaults (swing_slide, polynomial): RMS relative %.4f, max relative %.4f\n",
      s.groom.curves_num(), rigid_rms, rigid_max, default_rms, default_max);
  EXPECT_LT(rigid_rms, 0.01);
  EXPECT_LT(rigid_max, 0.1);
  // In the defaults the difference quotient also holds the sliding and the extension's re-fit,
  // which v leaves out by design, so it bounds v only loosely here (measured: RMS 0.04, max
  // 0.41); the transport itself is checked exactly in every mode against the reference
  // deformer (Reference.VelocityAndAccelerationInEveryMode: 5e-5 of the speed scale).
  EXPECT_LT(default_rms, 0.08);
  EXPECT_LT(default_max, 0.6);
}

// The blend runs with sixteen lanes (AVX-512) or eight (AVX2) where the CPU has them and one
// elsewhere; a run must give the same bits with each, with and without motion, at and past
// guide tips, rest included.
std::vector<const char*> wide_kernels() {
  std::vector<const char*> kernels;
  for (const char* k : {"avx2", "avx512"}) {
    if (use_blend_kernel(k)) kernels.push_back(k);
  }
  use_blend_kernel("auto");
  return kernels;
}

/// Every mode and extrapolation, each wide kernel against the generic one.
void expect_same_bits_in_every_kernel(const CurveSet& groom, const CurveSet& guides,
                                      const CurveSet& anim,
                                      const std::vector<const char*>& kernels) {
  const auto same = [](std::span<const Vec3f> a, std::span<const Vec3f> b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(Vec3f)) == 0;
  };
  for (const DeformMode mode :
       {DeformMode::Translate, DeformMode::SwingPinned, DeformMode::SwingSlide}) {
    for (const Extrapolation ex : {Extrapolation::Linear, Extrapolation::Polynomial}) {
      Params p;
      p.mode = mode;
      p.extrapolation = ex;
      ASSERT_TRUE(use_blend_kernel("generic"));
      const VelocityRun generic = run(groom, guides, anim, p);
      ASSERT_EQ(generic.mode, VelocityMode::Centred);
      for (const char* kernel : kernels) {
        ASSERT_TRUE(use_blend_kernel(kernel));
        const VelocityRun wide = run(groom, guides, anim, p);
        EXPECT_TRUE(same(generic.positions, wide.positions))
            << kernel << " " << int(mode) << " " << int(ex);
        EXPECT_TRUE(same(generic.velocity, wide.velocity))
            << kernel << " " << int(mode) << " " << int(ex);
        EXPECT_TRUE(same(generic.acceleration, wide.acceleration))
            << kernel << " " << int(mode) << " " << int(ex);
      }
      use_blend_kernel("auto");
    }
  }
}

TEST(Deform, EveryBlendKernelGivesTheSameBits) {
  const std::vector<const char*> kernels = wide_kernels();
  if (kernels.empty())
    GTEST_SKIP() << "this CPU has neither AVX2 nor AVX-512: only the generic blend runs here";
  scene::DemoSceneOptions o;
  o.curves = 3000;
  o.guides = 50;
  o.frames = 4;
  const scene::DemoScene s = scene::make_demo_scene(o);
  expect_same_bits_in_every_kernel(s.groom, s.guides_rest, s.guides_anim[2], kernels);
  // The scene reads guides past their tips (some guides are shorter than the curves they drive).
  const Capture capture = capture_guides(s.groom, s.guides_rest, Params());
  const GuideRest rest = prepare_guides_rest(s.guides_rest, capture, Params());
  const Binding binding = bind_groom(s.groom, capture, rest, Params());
  int extended = 0;
  for (int c = 0; c < s.groom.curves_num(); ++c) {
    const auto ids = capture.guides_of(c);
    for (const int g : ids) extended += binding.curve_length(c) > rest.length[g] ? 1 : 0;
  }
  EXPECT_GT(extended, 100);
}

// The sixteen-lane blend picks a block's segment ends from a 32-point window of the guide when
// they fit in one and reads them point by point when not: guides much denser than their curves
// (120 points against 20) take the second way, guides of 4 points read a window that runs past
// their last point. Both must give the generic kernel's bits.
TEST(Deform, EveryBlendKernelGivesTheSameBitsForDenseAndSparseGuides) {
  const std::vector<const char*> kernels = wide_kernels();
  if (kernels.empty())
    GTEST_SKIP() << "this CPU has neither AVX2 nor AVX-512: only the generic blend runs here";
  for (const int guide_points : {120, 4}) {
    SCOPED_TRACE("guides of " + std::to_string(guide_points) + " points");
    const CurveSet guides = test::patch_guides(5, guide_points, 3.0f, 11);
    const CurveSet groom = test::patch_groom(5, 300, 20, 3.5f, 12);
    expect_same_bits_in_every_kernel(groom, guides, spun(guides, Vec3f(2, 2, 0), 1.5f, 0.3f, true),
                                     kernels);
  }
}

/// `guides` with an `orient` point attribute: guide g turned by angle(g) about z (x, y, z, w),
/// the quaternion negated for the guides of `negated` (the same rotations).
CurveSet with_orient(const CurveSet& guides, const std::function<float(int)>& angle,
                     const std::function<bool(int)>& negated) {
  CurveSet out = guides;
  std::vector<float> q;
  for (int g = 0; g < guides.curves_num(); ++g) {
    const float half = 0.5f * angle(g), sign = negated(g) ? -1.0f : 1.0f;
    for (int j = 0; j < guides.points(g).size; ++j) {
      q.insert(q.end(), {0.0f, 0.0f, sign * std::sin(half), sign * std::cos(half)});
    }
  }
  out.point_attributes().add("orient", AttrType::Float32, 4).set_values(std::move(q));
  return out;
}

// The kernel that reads segment records knows each guide's sign alignment per frame when the
// guides' rotations lie close together (within 41 degrees of a common one, as quaternions), and
// aligns point by point otherwise. Either way the result must not depend on the sign of each
// guide's quaternions (q and -q are one rotation), bit for bit, and every kernel must agree.
TEST(Deform, TheSignOfEachGuidesRotationsDoesNotChangeTheBits) {
  const CurveSet guides = test::patch_guides(5, 12, 3.0f, 21);
  const CurveSet groom = test::patch_groom(5, 300, 12, 3.5f, 22);
  const CurveSet moved = spun(guides, Vec3f(2, 2, 0), 1.5f, 0.3f, true);
  const auto none = [](int) { return false; };
  const auto odd = [](int g) { return g % 2 == 1; };
  const auto first = [](int g) { return g == 0; };
  // Close together (0.1 to 0.6 rad), then spread over half a turn (0 to pi: some guides far
  // from any common rotation).
  const std::function<float(int)> spreads[] = {
      [](int g) { return 0.1f + 0.02f * g; },
      [&](int g) { return 3.1415927f * g / (guides.curves_num() - 1); }};
  const auto same = [](std::span<const Vec3f> a, std::span<const Vec3f> b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(Vec3f)) == 0;
  };
  std::vector<const char*> kernels = wide_kernels();
  kernels.insert(kernels.begin(), "generic");
  for (const auto& spread : spreads) {
    const CurveSet rest = with_orient(
        guides, [](int) { return 0.0f; }, none);
    const CurveSet anim = with_orient(moved, spread, none);
    for (const DeformMode mode : {DeformMode::SwingPinned, DeformMode::SwingSlide}) {
      Params p;
      p.mode = mode;
      ASSERT_TRUE(use_blend_kernel("generic"));
      const VelocityRun reference = run(groom, rest, anim, p);
      for (const char* kernel : kernels) {
        ASSERT_TRUE(use_blend_kernel(kernel));
        for (const auto& negated : {std::function<bool(int)>(none), std::function<bool(int)>(odd),
                                    std::function<bool(int)>(first)}) {
          const VelocityRun r = run(groom, rest, with_orient(moved, spread, negated), p);
          EXPECT_TRUE(same(reference.positions, r.positions)) << kernel << " mode " << int(mode);
          EXPECT_TRUE(same(reference.velocity, r.velocity)) << kernel << " mode " << int(mode);
        }
      }
      use_blend_kernel("auto");
    }
  }
}

}  // namespace
}  // namespace hair
