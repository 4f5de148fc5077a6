#include "hair/guides.h"

#include <gtest/gtest.h>

#include <cstdio>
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
