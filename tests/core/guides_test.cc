#include "hair/guides.h"

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <functional>
#include <numbers>

#include "patch_scene.h"
#include "reference/deform_reference.h"

namespace hair {
namespace {

/// One guide along a circular arc of radius 1 in the xz plane, `n` points up to angle `end`.
CurveSet arc_guide(int n, float end) {
  std::vector<int> counts{n};
  CurveSet g(counts);
  for (int j = 0; j < n; ++j) {
    const float a = end * float(j) / float(n - 1);
    g.positions_for_write()[j] = Vec3f(1.0f - std::cos(a), 0.0f, std::sin(a));
  }
  return g;
}

GuideRest rest_for(const CurveSet& guides, Params p, float max_u) {
  Capture capture;
  capture.guide_degenerate.assign(guides.curves_num(), 0);
  capture.guide_max_u.assign(guides.curves_num(), max_u);
  for (int g = 0; g < guides.curves_num(); ++g) {
    capture.frame_neighbors.push_back(g);
    capture.frame_neighbor_offsets.push_back(static_cast<int>(capture.frame_neighbors.size()));
  }
  return prepare_guides_rest(guides, capture, p);
}

TEST(Guides, ExtrapolationIsContinuousAtTheTip) {
  for (const Extrapolation ex : {Extrapolation::Linear, Extrapolation::Polynomial}) {
    Params p;
    p.extrapolation = ex;
    const CurveSet guide = arc_guide(12, 1.2f);
    const GuideRest rest = rest_for(guide, p, 2.0f);
    const GuideSample at_tip = sample_guide(rest, rest.state, 0, 1.0f);
    const GuideSample past = sample_guide(rest, rest.state, 0, 1.0f + 1e-4f);
    EXPECT_LT((past.position - at_tip.position).norm(), 2e-4f * rest.length[0]) << int(ex);
    EXPECT_LT((past.position - guide.positions()[11]).norm(), 1e-3f * rest.length[0]);
    if (ex == Extrapolation::Polynomial) {
      // The continuation follows the arc's tangent at the tip (angle 1.2).
      const Vec3f analytic(std::sin(1.2f), 0.0f, std::cos(1.2f));
      EXPECT_GT(past.tangent.dot(analytic), std::cos(0.02f));
      // ... and bends on like the arc: a quarter length further it is near the circle.
      const GuideSample far = sample_guide(rest, rest.state, 0, 1.25f);
      const float radius = (far.position - Vec3f(1, 0, 0)).norm();
      EXPECT_NEAR(radius, 1.0f, 0.02f);
    }
  }
}

// SPEC §3: the point past the tip lies at arc length (u - 1) L along the fitted parabola, to
// 1e-6 L. The reference measures the parabola's arc length by quadrature (no table); the fast
// path reads σ from its table (17 entries, refined where the interpolation would miss). Both fit
// the same parabola to the same points.
TEST(Guides, ExtensionArcLengthMatchesTheRequestedLength) {
  Params p;
  for (const float end : {1.5f, 0.6f}) {
    const CurveSet guide = arc_guide(10, end);
    const GuideRest rest = rest_for(guide, p, 3.0f);
    const double length = rest.length[0];
    std::vector<reference::Vec3> points;
    for (const Vec3f& x : guide.positions()) points.push_back(x.cast<double>());
    std::vector<double> arc(points.size(), 0.0);
    for (std::size_t j = 1; j < points.size(); ++j)
      arc[j] = arc[j - 1] + (points[j] - points[j - 1]).norm();
    const reference::Extension x =
        reference::fit_extension(points, arc, arc.back(), p.extrapolation);
    ASSERT_FALSE(x.c.isZero()) << "the arc should extend as a parabola";
    double worst = 0.0;
    for (int i = 1; i <= 200; ++i) {
      const double u = 1.0 + 2.0 * i / 200.0;
      const Vec3f fast = sample_guide(rest, rest.state, 0, float(u)).position;
      const reference::Vec3 exact = reference::extension_point(x, (u - 1.0) * length);
      worst = std::max(worst, (fast.cast<double>() - exact).norm());
    }
    std::printf(
        "  arc to %.1f rad: largest distance from the point at arc length (u - 1) L: %.2e L\n", end,
        worst / length);
    EXPECT_LT(worst, 1e-6 * length);
  }
}

TEST(Guides, RestStateHasIdentityRotations) {
  const CurveSet guides = test::patch_guides(3, 10, 2.0f, 4);
  Params p;
  const GuideRest rest = rest_for(guides, p, 1.0f);
  for (const Quatf& q : rest.state.rotations) EXPECT_TRUE(q.isApprox(Quatf::Identity()));
  // Rest frames are orthonormal and their tangents follow the curve.
  for (int i = 0; i < guides.points_num(); ++i) {
    EXPECT_TRUE((rest.frames[i].transpose() * rest.frames[i]).isIdentity(1e-9));
    EXPECT_NEAR(rest.frames[i].determinant(), 1.0, 1e-9);
  }
}

TEST(Guides, AnimatedRotationsMatchARigidRotation) {
  Params p;
  const CurveSet guides = test::patch_guides(4, 12, 3.0f, 9);
  Capture capture;
  capture.guide_degenerate.assign(guides.curves_num(), 0);
  capture.guide_max_u.assign(guides.curves_num(), 1.0f);
  for (int g = 0; g < guides.curves_num(); ++g) {  // all 16 guides are everyone's neighbours
    for (int o = 0; o < guides.curves_num(); ++o) capture.frame_neighbors.push_back(o);
    capture.frame_neighbor_offsets.push_back(static_cast<int>(capture.frame_neighbors.size()));
  }
  const GuideRest rest = prepare_guides_rest(guides, capture, p);
  const Eigen::Matrix3f r = Eigen::AngleAxisf(2.5f, Vec3f(1, 2, 3).normalized()).toRotationMatrix();
  GuideState state;
  std::vector<std::string> warnings;
  prepare_guides_anim(rest, test::transformed(guides, r, Vec3f(1, 2, 3)), p, state, &warnings);
  EXPECT_TRUE(warnings.empty());
  const Quatf expected(r);
  for (const Quatf& q : state.rotations) EXPECT_GT(std::abs(q.dot(expected)), 1.0f - 1e-6f);
}

/// A helix of radius 1 and pitch `pitch` per radian about z, `n` points at uniform angle up to
/// `end`, moved by `shift`.
CurveSet helix_guide(int n, double end, double pitch, const Vec3d& shift) {
  std::vector<int> counts{n};
  CurveSet g(counts);
  for (int j = 0; j < n; ++j) {
    const double t = end * j / (n - 1);
    g.positions_for_write()[j] = (Vec3d(std::cos(t), std::sin(t), pitch * t) + shift).cast<float>();
  }
  return g;
}

/// The rotation-minimising normals along a helix of radius 1 whose tangent is
/// (-sin t, cos t, pitch) / |.|, from `normal` at t = ts[0] to every ts[k]: the transport
/// equation dN/dt = -(N . dT/dt) T integrated by RK4 in 64 steps per interval. Independent of
/// the double reflection the guides use.
std::vector<Vec3d> transported_normals(double pitch, const Vec3d& normal,
                                       const std::vector<double>& ts) {
  const double speed = std::sqrt(1.0 + pitch * pitch);
  const auto derivative = [&](double t, const Vec3d& n) -> Vec3d {
    const Vec3d tangent = Vec3d(-std::sin(t), std::cos(t), pitch) / speed;
    const Vec3d turn = Vec3d(-std::cos(t), -std::sin(t), 0.0) / speed;
    return -n.dot(turn) * tangent;
  };
  std::vector<Vec3d> out{normal};
  Vec3d n = normal;
  for (std::size_t k = 1; k < ts.size(); ++k) {
    const double h = (ts[k] - ts[k - 1]) / 64.0;
    for (int i = 0; i < 64; ++i) {
      const double t = ts[k - 1] + i * h;
      const Vec3d k1 = derivative(t, n);
      const Vec3d k2 = derivative(t + h / 2, n + h / 2 * k1);
      const Vec3d k3 = derivative(t + h / 2, n + h / 2 * k2);
      const Vec3d k4 = derivative(t + h, n + h * k3);
      n += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
    out.push_back(n);
  }
  return out;
}

// SPEC §4 on a helix, at rest and stretched to twice its pitch (not a rigid motion):
// - the root frame: T_0 the first chord, N_0 = T_0 x (the world axis least aligned), B = T x N;
//   animated (one guide: no neighbours to fit M, so M = I with a warning), the rest frame turned
//   by the smallest rotation from the rest T_0 to the animated one;
// - every frame's tangent is normalize(p_{j+1} - p_{j-1});
// - the normals are rotation-minimising: they converge to the helix's own rotation-minimising
//   frames (the transport equation, integrated from the guide's frame at point 1) as the
//   sampling is refined. Double reflection is fourth order with exact tangents (Wang et al.
//   2008); the centred-difference tangents are second order (on a helix sampled at step h they
//   are the tangents of the helix of pitch b h / sin h), so the error falls by ~4 per halving of
//   h. A frame that is not rotation-minimising (Frenet, or a fixed axis projected) converges to
//   a different frame and its error does not fall.
TEST(Guides, FramesAreTheRootRuleThenRotationMinimisingAlongTheCurve) {
  const double end = 3.0 * std::numbers::pi;
  const auto chord_tangent = [](const CurveSet& g, int a, int b) {
    return (g.positions()[b].cast<double>() - g.positions()[a].cast<double>()).normalized();
  };
  // The worst normal error at rest and animated for a guide of `points` points.
  const auto normal_errors = [&](int points) {
    Params p;
    const CurveSet rest_guide = helix_guide(points, end, 0.25, Vec3d::Zero());
    const CurveSet anim_guide = helix_guide(points, end, 0.5, Vec3d(0.5, -1.0, 2.0));
    const GuideRest rest = rest_for(rest_guide, p, 1.0f);
    GuideState state;
    std::vector<std::string> warnings;
    prepare_guides_anim(rest, anim_guide, p, state, &warnings);
    EXPECT_EQ(warnings.size(), 1u) << "one guide: M cannot be fitted and is the identity";
    const auto anim_frame = [&](int j) -> Eigen::Matrix3d {
      return state.rotations[j].cast<double>().toRotationMatrix() * rest.frames[j];
    };
    if (points == 121) {  // the root frames, once
      const Vec3d t0 = chord_tangent(rest_guide, 0, 1);
      const Vec3d a = t0.cwiseAbs();
      const Vec3d axis = a.x() <= a.y() && a.x() <= a.z() ? Vec3d::UnitX()
                         : a.y() <= a.z()                 ? Vec3d::UnitY()
                                                          : Vec3d::UnitZ();
      const Vec3d n0 = t0.cross(axis).normalized();
      EXPECT_LT((rest.frames[0].col(0) - t0).norm(), 1e-12);
      EXPECT_LT((rest.frames[0].col(1) - n0).norm(), 1e-12);
      EXPECT_LT((rest.frames[0].col(2) - t0.cross(n0)).norm(), 1e-12);
      const Vec3d t0_anim = chord_tangent(anim_guide, 0, 1);
      const Eigen::Matrix3d turn =
          Eigen::Quaterniond::FromTwoVectors(t0, t0_anim).toRotationMatrix();
      EXPECT_LT((anim_frame(0) - turn * rest.frames[0]).norm(), 1e-6);
    }
    struct Case {
      const char* name;
      const CurveSet& guide;
      double pitch;
      std::function<Eigen::Matrix3d(int)> frame;
    };
    std::vector<double> ts;
    for (int j = 1; j < points - 1; ++j) ts.push_back(end * j / (points - 1));
    std::array<double, 2> out{};
    int k = 0;
    for (const Case& c : {Case{"rest", rest_guide, 0.25, [&](int j) { return rest.frames[j]; }},
                          Case{"animated", anim_guide, 0.5, anim_frame}}) {
      SCOPED_TRACE(c.name);
      double worst_tangent = 0.0, worst_orthonormal = 0.0, worst_normal = 0.0;
      for (int j = 0; j < points; ++j) {
        const Eigen::Matrix3d f = c.frame(j);
        const Vec3d t = chord_tangent(c.guide, std::max(j - 1, 0), std::min(j + 1, points - 1));
        worst_tangent = std::max(worst_tangent, (f.col(0) - t).norm());
        worst_orthonormal =
            std::max(worst_orthonormal, (f.transpose() * f - Eigen::Matrix3d::Identity()).norm() +
                                            std::abs(f.determinant() - 1.0));
      }
      const std::vector<Vec3d> normals = transported_normals(c.pitch, c.frame(1).col(1), ts);
      for (int j = 1; j < points - 1; ++j)
        worst_normal = std::max(worst_normal, (c.frame(j).col(1) - normals[j - 1]).norm());
      std::printf("  %d points, %s: tangents within %.2e, normals within %.2e of the helix's\n",
                  points, c.name, worst_tangent, worst_normal);
      EXPECT_LT(worst_orthonormal, 1e-6);
      EXPECT_LT(worst_tangent, 1e-6);
      out[k++] = worst_normal;
    }
    return out;
  };
  const std::array<double, 2> coarse = normal_errors(61);
  const std::array<double, 2> medium = normal_errors(121);
  const std::array<double, 2> fine = normal_errors(241);
  for (int k = 0; k < 2; ++k) {
    EXPECT_GT(coarse[k] / medium[k], 3.0) << "second order from 61 to 121 points, case " << k;
    EXPECT_GT(medium[k] / fine[k], 3.0) << "second order from 121 to 241 points, case " << k;
    EXPECT_LT(fine[k], 1e-3) << "241 points, case " << k;
  }
}

TEST(Guides, AnimatedGuidesAreCheckedAgainstRest) {
  const CurveSet guides = test::patch_guides(2, 5, 1.0f, 1);
  CurveSet anim = guides;
  anim.positions_for_write()[7] = Vec3f(NAN, 0, 0);
  try {
    check_guides_anim(guides, anim);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("guide 1, point 2"), std::string::npos) << e.what();
  }
  const std::vector<int> pick{0, 1, 2};
  EXPECT_THROW(check_guides_anim(guides, guides.subset(pick)), InputError);
  CurveSet with_v = guides;
  with_v.point_attributes().add("v", AttrType::Float32, 3).values_for_write<float>()[3 * 13 + 1] =
      INFINITY;
  try {
    check_guides_anim(guides, with_v);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'v'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("guide 2, point 3"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hair
