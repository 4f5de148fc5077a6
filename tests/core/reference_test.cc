// The oracle test: every blend kernel the CPU runs against the reference deformer
// (core/src/reference/), on seeded random scenes whose guides bend, stretch and twist
// non-rigidly, in every mode and option of SPEC §3–§6.
//
// Tolerances, derived from how the fast path computes:
// - Positions before length preservation: the fast path keeps positions, offsets and guide
//   points in float (unit roundoff u = 6e-8) at coordinates up to X = 1.6 L from the origin
//   here; a blended point reads K = 4 guides (an interpolation between two points and a
//   weighted sum, about 5 roundings each) and adds a rotated offset: about 20 roundings of
//   size u X, 2e-6 L if they all added up (the extension's table and the blend's nlerp, the same
//   in the reference, add nothing comparable). Bound: 2e-6 L.
// - Length preservation (SPEC §5.2) carries an error at one point into the next and, where the
//   curve is compressed, amplifies it: a step towards a direction d of length |d| < l moves the
//   next point by l / |d| times a sideways error. The reference returns per point the
//   condition κ of its chain (reference::preserve_length); the bound is 2e-6 L κ.
// - Velocities and accelerations: the guides' angular rates come from logs of rotations one
//   frame apart (h = 1/24 s); the blend reads the motion in float. Relative to the point's
//   speed scale (|v_B| + |w| L): 5e-5; accelerations, which take second differences (a rotation
//   error of u divided by h²), relative to |a_B| + |alpha| L + |w|² L: 1e-3.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "hair/capture.h"
#include "hair/deform.h"
#include "hair/guides.h"
#include "hair/velocity.h"
#include "reference/deform_reference.h"

namespace hair {
namespace {

using reference::Vec3;

constexpr double kPi = 3.14159265358979323846;

struct SceneOptions {
  std::uint32_t seed = 1;
  int curves = 60;
  int curve_points = 24;
  /// Points of the guides (dense: more than the curves, sparse: fewer).
  int guide_points = 12;
  int guides = 12;
  /// Guide lengths relative to their curves (< 1: curves read past the guide tips).
  double guide_length_scale = 1.0;
  bool motion = false;
  bool accel = true;
  bool twist_attribute = false;
  bool twist_rate = false;
  bool orient = false;
};

/// The animated state of a guide point at time t: bent about the x axis by an angle growing
/// with arc length (non-rigid), stretched along the guide, twisted (for `orient`/`twist`),
/// then turned and moved as a whole.
struct Animation {
  double bend = 0.9;  // radians at the tip
  double stretch = 0.08;
  double turn = 0.35;
  double spin = 1.2;  // radians per second of the turn (for v and accel)

  Vec3 at(const Vec3& root, const Vec3& rest, double s, double length, double t) const {
    const double f = s / length;
    const double phase = 1.0 + 0.5 * std::sin(2.0 * t);
    // Bend: rotate the offset from the root about x by bend * f^2 * phase.
    const Eigen::AngleAxisd bending(bend * f * f * phase, Vec3::UnitX());
    Vec3 local = bending * (rest - root);
    local *= 1.0 + stretch * f * std::sin(3.0 * t + f);
    const Eigen::AngleAxisd turning(turn * std::sin(spin * t), Vec3(0.3, 1.0, 0.2).normalized());
    return turning * (root + local) + Vec3(0.2 * t, 0.1 * std::sin(t), 0.0);
  }
  double twist(double f, double t) const { return 0.6 * f * std::sin(1.5 * t); }
};

struct Scene {
  CurveSet groom;
  CurveSet guides_rest;
  CurveSet guides_anim;
};

CurveSet make_curves(std::mt19937& rng, int count, int points, double length_scale,
                     std::vector<Vec3>* r_roots = nullptr) {
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  std::vector<int> counts(count, points);
  CurveSet curves(counts);
  auto pos = curves.positions_for_write();
  for (int c = 0; c < count; ++c) {
    const Vec3 root(0.6 * uni(rng), 0.1 * uni(rng), 0.6 * uni(rng));
    if (r_roots != nullptr) r_roots->push_back(root);
    const double length = length_scale * (1.0 + 0.3 * uni(rng));
    const Vec3 lean(0.3 * uni(rng), 1.0, 0.3 * uni(rng));
    const double wave = 0.15 * uni(rng);
    for (int j = 0; j < points; ++j) {
      const double f = double(j) / (points - 1);
      Vec3 p = root + lean.normalized() * (f * length);
      p += Vec3(wave * std::sin(7.0 * f), 0.0, wave * std::cos(5.0 * f) - wave);
      pos[c * points + j] = p.cast<float>();
    }
  }
  return curves;
}

Scene make_scene(const SceneOptions& o) {
  std::mt19937 rng(o.seed);
  Scene scene;
  scene.groom = make_curves(rng, o.curves, o.curve_points, 1.0);
  scene.guides_rest = make_curves(rng, o.guides, o.guide_points, o.guide_length_scale);
  const Animation anim;
  const double t = 0.4;
  const double h = 1.0 / 24.0;
  const int points = scene.guides_rest.points_num();
  scene.guides_anim = scene.guides_rest;
  std::vector<float> v(3 * points), a(3 * points), twist(points), twist_rest(points), rate(points);
  std::vector<float> orient_rest(4 * points), orient_anim(4 * points);
  auto out = scene.guides_anim.positions_for_write();
  for (int g = 0; g < scene.guides_rest.curves_num(); ++g) {
    const IndexRange pts = scene.guides_rest.points(g);
    const Vec3 root = scene.guides_rest.positions()[pts.start].cast<double>();
    double length = 0.0;
    for (int j = 1; j < pts.size; ++j) {
      length += (scene.guides_rest.positions()[pts.start + j] -
                 scene.guides_rest.positions()[pts.start + j - 1])
                    .cast<double>()
                    .norm();
    }
    double s = 0.0;
    for (int j = 0; j < pts.size; ++j) {
      const int i = pts.start + j;
      const Vec3 rest = scene.guides_rest.positions()[i].cast<double>();
      if (j > 0) s += (rest - scene.guides_rest.positions()[i - 1].cast<double>()).norm();
      const Vec3 now = anim.at(root, rest, s, length, t);
      out[i] = now.cast<float>();
      // v and accel from the animation's own neighbouring frames (centred differences).
      const Vec3 before = anim.at(root, rest, s, length, t - h);
      const Vec3 after = anim.at(root, rest, s, length, t + h);
      const Vec3 vi = (after - before) / (2 * h);
      const Vec3 ai = (after - 2 * now + before) / (h * h);
      for (int k = 0; k < 3; ++k) {
        v[3 * i + k] = float(vi[k]);
        a[3 * i + k] = float(ai[k]);
      }
      const double f = s / length;
      twist_rest[i] = float(0.1 * f);
      twist[i] = float(0.1 * f + anim.twist(f, t));
      rate[i] = float((anim.twist(f, t + h) - anim.twist(f, t - h)) / (2 * h));
      // orient: a frame turning about the guide's lean with arc length, more when animated.
      const Eigen::Quaterniond qr(Eigen::AngleAxisd(0.3 * f, Vec3::UnitY()));
      const Eigen::Quaterniond qa = Eigen::Quaterniond(Eigen::AngleAxisd(
                                        0.4 * f + 0.2 * t, Vec3(0.2, 1.0, 0.1).normalized())) *
                                    Eigen::Quaterniond(Eigen::AngleAxisd(0.25 * f, Vec3::UnitX())) *
                                    qr;
      const Eigen::Quaterniond* qs[2] = {&qr, &qa};
      float* dst[2] = {&orient_rest[4 * i], &orient_anim[4 * i]};
      for (int k = 0; k < 2; ++k) {
        dst[k][0] = float(qs[k]->x());
        dst[k][1] = float(qs[k]->y());
        dst[k][2] = float(qs[k]->z());
        dst[k][3] = float(qs[k]->w());
      }
    }
  }
  const auto add = [](CurveSet& curves, const char* name, int k, const std::vector<float>& values,
                      const char* qualifier) {
    Attribute& attr = curves.point_attributes().add(name, AttrType::Float32, k);
    attr.set_values(std::vector<float>(values));
    if (qualifier != nullptr) attr.set_qualifier(qualifier);
  };
  if (o.motion) {
    add(scene.guides_anim, "v", 3, v, "vector");
    if (o.accel) add(scene.guides_anim, "accel", 3, a, "vector");
  }
  if (o.twist_attribute) {
    add(scene.guides_rest, "twist", 1, twist_rest, nullptr);
    add(scene.guides_anim, "twist", 1, twist, nullptr);
  }
  if (o.twist_rate) add(scene.guides_anim, "twist_rate", 1, rate, nullptr);
  if (o.orient) {
    add(scene.guides_rest, "orient", 4, orient_rest, "quaternion");
    add(scene.guides_anim, "orient", 4, orient_anim, "quaternion");
  }
  return scene;
}

/// The fast path's result for one scene: capture, bind, prepare, motion, deform_groom.
struct Fast {
  Capture capture;
  std::vector<Vec3f> positions, velocity, acceleration;
  VelocityMode mode = VelocityMode::None;
};

Fast run_fast(const Scene& scene, const Params& params, std::span<const Vec3f> root_targets) {
  Fast f;
  f.capture = capture_guides(scene.groom, scene.guides_rest, params);
  const GuideRest rest = prepare_guides_rest(scene.guides_rest, f.capture, params);
  const Binding binding = bind_groom(scene.groom, f.capture, rest, params);
  check_guides_anim(scene.guides_rest, scene.guides_anim);
  GuideState state;
  prepare_guides_anim(rest, scene.guides_anim, params, state);
  MotionWorkspace ws;
  GuideMotion motion;
  compute_guide_motion(rest, scene.guides_anim, state, params, ws, motion);
  f.mode = motion.mode;
  const int n = scene.groom.points_num();
  f.positions.resize(n);
  if (f.mode != VelocityMode::None) f.velocity.resize(n);
  if (f.mode == VelocityMode::Centred) f.acceleration.resize(n);
  deform_groom({scene.groom, f.capture, binding, rest, state, params, root_targets,
                f.mode != VelocityMode::None ? &motion : nullptr},
               {f.positions, f.velocity, f.acceleration});
  return f;
}

/// The worst disagreements of one run, each relative to its scale.
struct Worst {
  /// Position error / (L κ), κ the condition of length preservation at the point.
  double position = 0.0;
  double raw_position = 0.0;
  double condition = 1.0;
  double velocity = 0.0;
  double acceleration = 0.0;
  int curve = -1;
};

Worst compare(const Scene& scene, const Fast& fast, const reference::Result& ref) {
  Worst worst;
  for (int c = 0; c < scene.groom.curves_num(); ++c) {
    const IndexRange pts = scene.groom.points(c);
    double length = 0.0;
    for (int j = 1; j < pts.size; ++j) {
      length +=
          (scene.groom.positions()[pts.start + j] - scene.groom.positions()[pts.start + j - 1])
              .cast<double>()
              .norm();
    }
    double speed = 0.0, accel_scale = 0.0;
    for (const int i : pts) {
      if (!ref.velocity.empty()) {
        speed = std::max(speed,
                         ref.blended[i].motion.v.norm() + ref.blended[i].motion.w.norm() * length);
      }
      if (!ref.acceleration.empty()) {
        const auto& m = ref.blended[i].motion;
        accel_scale = std::max(accel_scale,
                               m.a.norm() + m.alpha.norm() * length + m.w.squaredNorm() * length);
      }
    }
    for (const int i : pts) {
      // Relative to L and to the condition of length preservation at the point (1 elsewhere).
      const double dp = (fast.positions[i].cast<double>() - ref.positions[i]).norm() / length;
      worst.raw_position = std::max(worst.raw_position, dp);
      worst.condition = std::max(worst.condition, ref.length_condition[i]);
      if (dp / ref.length_condition[i] > worst.position) {
        worst.position = dp / ref.length_condition[i];
        worst.curve = c;
      }
      if (!ref.velocity.empty() && speed > 0) {
        worst.velocity = std::max(
            worst.velocity, (fast.velocity[i].cast<double>() - ref.velocity[i]).norm() / speed);
      }
      if (!ref.acceleration.empty() && accel_scale > 0) {
        worst.acceleration = std::max(
            worst.acceleration,
            (fast.acceleration[i].cast<double>() - ref.acceleration[i]).norm() / accel_scale);
      }
    }
  }
  return worst;
}

constexpr double kPositionTolerance = 2e-6;
constexpr double kVelocityTolerance = 5e-5;
constexpr double kAccelerationTolerance = 1e-3;

/// Runs `scene` with `params` in every kernel the CPU has and checks each against the
/// reference; kernels the CPU lacks are reported as skipped by name.
void expect_every_kernel_matches(const std::string& name, const Scene& scene, const Params& params,
                                 std::span<const Vec3f> root_targets = {}) {
  SCOPED_TRACE(name);
  const Capture capture = capture_guides(scene.groom, scene.guides_rest, params);
  int captured = 0;
  for (int c = 0; c < capture.curves_num(); ++c) captured += capture.is_captured(c) ? 1 : 0;
  ASSERT_GT(captured, scene.groom.curves_num() / 2) << "the scene should capture most curves";
  const reference::Result ref = reference::deform(scene.groom, scene.guides_rest, scene.guides_anim,
                                                  capture, params, root_targets);
  // The scene must move the groom (a comparison of two copies at rest proves nothing).
  double moved = 0.0;
  for (int i = 0; i < scene.groom.points_num(); ++i) {
    moved = std::max(moved, (ref.positions[i] - scene.groom.positions()[i].cast<double>()).norm());
  }
  EXPECT_GT(moved, 0.05) << "the guides hardly move the groom";
  for (const char* kernel : {"generic", "avx2", "avx512"}) {
    if (!use_blend_kernel(kernel)) {
      std::printf("[ SKIPPED  ] %s: kernel %s (this CPU cannot run it)\n", name.c_str(), kernel);
      continue;
    }
    const Fast fast = run_fast(scene, params, root_targets);
    ASSERT_EQ(fast.mode, ref.velocity_mode);
    const Worst w = compare(scene, fast, ref);
    std::printf(
        "[ WORST    ] %-44s %-7s position %.2e L κ (curve %d; %.2e L, κ up to %.0f), v %.2e, accel "
        "%.2e\n",
        name.c_str(), kernel, w.position, w.curve, w.raw_position, w.condition, w.velocity,
        w.acceleration);
    EXPECT_LT(w.position, kPositionTolerance)
        << kernel
        << ": positions (relative to L times the condition of length preservation), curve "
        << w.curve;
    EXPECT_LT(w.velocity, kVelocityTolerance) << kernel << ": velocities";
    EXPECT_LT(w.acceleration, kAccelerationTolerance) << kernel << ": accelerations";
  }
  use_blend_kernel("auto");
}

Params with_mode(DeformMode mode) {
  Params p;
  p.mode = mode;
  return p;
}

const DeformMode kModes[] = {DeformMode::Translate, DeformMode::SwingPinned,
                             DeformMode::SwingSlide};
const char* kModeNames[] = {"translate", "swing_pinned", "swing_slide"};

TEST(Reference, EveryModeOnBentStretchedGuides) {
  for (int m = 0; m < 3; ++m) {
    for (const std::uint32_t seed : {1u, 2u}) {
      SceneOptions o;
      o.seed = seed;
      expect_every_kernel_matches(std::string(kModeNames[m]) + " seed " + std::to_string(seed),
                                  make_scene(o), with_mode(kModes[m]));
    }
  }
}

TEST(Reference, DenseAndSparseGuides) {
  for (const int guide_points : {4, 40}) {
    SceneOptions o;
    o.guide_points = guide_points;
    o.seed = 3;
    for (int m = 0; m < 3; ++m) {
      expect_every_kernel_matches(
          std::string(kModeNames[m]) + " guides of " + std::to_string(guide_points) + " points",
          make_scene(o), with_mode(kModes[m]));
    }
  }
}

TEST(Reference, GuidesShorterAndLongerThanTheirCurves) {
  for (const double scale : {0.55, 1.6}) {
    for (const Extrapolation e : {Extrapolation::Polynomial, Extrapolation::Linear}) {
      SceneOptions o;
      o.guide_length_scale = scale;
      o.seed = 4;
      Params p = with_mode(DeformMode::SwingSlide);
      p.extrapolation = e;
      p.min_length_ratio = 0.0;
      p.min_length_ratio_relaxed = 0.0;
      expect_every_kernel_matches(std::string("guides x") + std::to_string(scale).substr(0, 4) +
                                      (e == Extrapolation::Linear ? " linear" : " polynomial"),
                                  make_scene(o), p);
    }
  }
}

TEST(Reference, PreserveLengthOffInTranslateAndTightening) {
  SceneOptions o;
  o.seed = 5;
  Params p = with_mode(DeformMode::Translate);
  p.preserve_length = false;
  expect_every_kernel_matches("translate, preserve_length off", make_scene(o), p);
  for (int m = 0; m < 3; ++m) {
    Params t = with_mode(kModes[m]);
    t.tightening = 0.7;
    expect_every_kernel_matches(std::string(kModeNames[m]) + " tightening 0.7", make_scene(o), t);
  }
}

TEST(Reference, TwistAttributeAndParameterInEveryExtension) {
  for (const TwistExtension e :
       {TwistExtension::Extrapolate, TwistExtension::Hold, TwistExtension::Normalize}) {
    SceneOptions o;
    o.seed = 6;
    o.twist_attribute = true;
    o.guide_length_scale = 0.7;  // curves read past the tips, where the extensions differ
    Params p = with_mode(DeformMode::SwingSlide);
    p.use_twist = true;
    p.twist = 0.8;
    p.twist_extension = e;
    p.min_length_ratio = 0.0;
    const char* names[] = {"extrapolate", "hold", "normalize"};
    expect_every_kernel_matches(std::string("twist ") + names[int(e)], make_scene(o), p);
    o.twist_attribute = false;
    expect_every_kernel_matches(std::string("twist parameter only ") + names[int(e)], make_scene(o),
                                p);
  }
}

TEST(Reference, OrientAttribute) {
  SceneOptions o;
  o.seed = 7;
  o.orient = true;
  for (int m = 1; m < 3; ++m) {
    expect_every_kernel_matches(std::string(kModeNames[m]) + " orient", make_scene(o),
                                with_mode(kModes[m]));
  }
}

TEST(Reference, VelocityAndAccelerationInEveryMode) {
  for (const bool accel : {true, false}) {
    SceneOptions o;
    o.seed = 8;
    o.motion = true;
    o.accel = accel;
    for (int m = 0; m < 3; ++m) {
      expect_every_kernel_matches(std::string(kModeNames[m]) + (accel ? " v + accel" : " v only"),
                                  make_scene(o), with_mode(kModes[m]));
    }
  }
  SceneOptions o;
  o.seed = 9;
  o.motion = true;
  o.twist_attribute = true;
  o.twist_rate = true;
  o.guide_length_scale = 0.7;
  Params p = with_mode(DeformMode::SwingPinned);
  p.min_length_ratio = 0.0;
  expect_every_kernel_matches("swing_pinned v, twist_rate, past the tips", make_scene(o), p);
  o.orient = true;
  expect_every_kernel_matches("swing_pinned v, orient", make_scene(o), p);
}

TEST(Reference, RootAttachment) {
  SceneOptions o;
  o.seed = 10;
  const Scene scene = make_scene(o);
  // Attachment points: each root moved by a smooth field (as a skin would move it).
  std::vector<Vec3f> targets;
  for (int c = 0; c < scene.groom.curves_num(); ++c) {
    const Vec3f root = scene.groom.positions()[scene.groom.offsets()[c]];
    targets.push_back(root + Vec3f(0.1f * std::sin(root.x()), 0.3f, 0.05f * root.z()));
  }
  for (int m = 0; m < 3; ++m) {
    expect_every_kernel_matches(std::string(kModeNames[m]) + " root attachment", scene,
                                with_mode(kModes[m]), targets);
  }
}

}  // namespace
}  // namespace hair
