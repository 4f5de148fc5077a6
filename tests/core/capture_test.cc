#include "hair/capture.h"

#include <gtest/gtest.h>

#include <algorithm>

#include <numbers>

#include "patch_scene.h"

namespace hair {
namespace {

/// Straight curves: each given by root and tip, `n` points.
CurveSet straight_curves(const std::vector<std::pair<Vec3f, Vec3f>>& ends, int n = 4) {
  std::vector<int> counts(ends.size(), n);
  CurveSet curves(counts);
  auto p = curves.positions_for_write();
  for (std::size_t c = 0; c < ends.size(); ++c) {
    for (int j = 0; j < n; ++j) {
      p[c * n + j] = ends[c].first + (ends[c].second - ends[c].first) * (float(j) / float(n - 1));
    }
  }
  return curves;
}

std::vector<int> guides_of(const Capture& capture, int c) {
  const auto ids = capture.guides_of(c);
  std::vector<int> v(ids.begin(), ids.end());
  std::sort(v.begin(), v.end());
  return v;
}

// Uniform weights, so that a candidate at exactly the effective radius (a Shepard weight of 0,
// dropped) still shows in the candidate set.
Params one_pass() {
  Params p;
  p.iterations = 1;
  p.weight_kernel = WeightKernel::Uniform;
  p.radius_mode = RadiusMode::Explicit;
  p.radius = 1.0;
  p.radius_scale = 1.0;
  return p;
}

TEST(Capture, RadiusCriterionIncludesTheBoundaryAndExcludesBeyond) {
  const CurveSet guides = straight_curves(
      {{{0, 0, 0}, {0, 0, 1}}, {{1, 0, 0}, {1, 0, 1}}, {{1.01f, 0, 0}, {1.01f, 0, 1}}});
  const CurveSet groom = straight_curves({{{0, 0, 0}, {0, 0, 1}}});
  const Capture capture = capture_guides(groom, guides, one_pass());
  EXPECT_EQ(guides_of(capture, 0), (std::vector<int>{0, 1}));
}

TEST(Capture, AngleCriterion) {
  // Guide 1 leans 0.4 rad, guide 2 leans 0.6 rad away from the curve's direction.
  const auto lean = [](float x, float a) {
    return std::pair<Vec3f, Vec3f>{{x, 0, 0}, {x + std::sin(a), 0, std::cos(a)}};
  };
  const CurveSet guides = straight_curves({lean(0.1f, 0.4f), lean(-0.1f, 0.6f)});
  const CurveSet groom = straight_curves({{{0, 0, 0}, {0, 0, 1}}});
  Params p = one_pass();
  p.max_angle = 0.5;
  EXPECT_EQ(guides_of(capture_guides(groom, guides, p), 0), (std::vector<int>{0}));
  p.max_angle = 0.7;
  EXPECT_EQ(guides_of(capture_guides(groom, guides, p), 0), (std::vector<int>{0, 1}));
  p.max_angle = std::numbers::pi;  // everything, even a guide pointing the other way
  const CurveSet reversed = straight_curves({{{0.1f, 0, 0}, {0.1f, 0, -1}}});
  EXPECT_EQ(guides_of(capture_guides(groom, reversed, p), 0), (std::vector<int>{0}));
}

TEST(Capture, LengthRatioCriteria) {
  const CurveSet guides = straight_curves({{{0.1f, 0, 0}, {0.1f, 0, 0.4f}},    // 0.4 of the curve
                                           {{-0.1f, 0, 0}, {-0.1f, 0, 1.0f}},  // same length
                                           {{0, 0.1f, 0}, {0, 0.1f, 3.5f}}});  // 3.5x
  const CurveSet groom = straight_curves({{{0, 0, 0}, {0, 0, 1}}});
  Params p = one_pass();
  p.min_length_ratio = 0.5;
  EXPECT_EQ(guides_of(capture_guides(groom, guides, p), 0), (std::vector<int>{1, 2}));
  p.use_max_length_ratio = true;
  p.max_length_ratio = 3.0;
  EXPECT_EQ(guides_of(capture_guides(groom, guides, p), 0), (std::vector<int>{1}));
  p.min_length_ratio = 0.3;
  EXPECT_EQ(guides_of(capture_guides(groom, guides, p), 0), (std::vector<int>{0, 1}));
}

TEST(Capture, NearestFirstUpToMaxGuidesWithTiesByIndex) {
  const CurveSet guides = straight_curves({{{0.3f, 0, 0}, {0.3f, 0, 1}},
                                           {{-0.2f, 0, 0}, {-0.2f, 0, 1}},
                                           {{0.2f, 0, 0}, {0.2f, 0, 1}},
                                           {{0, 0.1f, 0}, {0, 0.1f, 1}}});
  const CurveSet groom = straight_curves({{{0, 0, 0}, {0, 0, 1}}});
  Params p = one_pass();
  p.max_guides = 2;
  // Distances 0.3, 0.2, 0.2, 0.1: guide 3, then the tie 1 vs 2 goes to the lower index.
  EXPECT_EQ(guides_of(capture_guides(groom, guides, p), 0), (std::vector<int>{1, 3}));
}

TEST(Capture, WeightsSumToOneAndFavourTheNearest) {
  const CurveSet guides = test::patch_guides(6, 12, 4.0f, 7);
  const CurveSet groom = test::patch_groom(6, 500, 16, 4.0f, 11);
  for (const WeightKernel kernel :
       {WeightKernel::Shepard, WeightKernel::Gaussian, WeightKernel::Uniform}) {
    Params p;
    p.weight_kernel = kernel;
    CaptureStats stats;
    const Capture capture = capture_guides(groom, guides, p, &stats);
    EXPECT_GT(stats.captured, 450);
    int nearest_first = 0, checked = 0;
    for (int c = 0; c < capture.curves_num(); ++c) {
      const auto w = capture.weights_of(c);
      const auto ids = capture.guides_of(c);
      if (w.empty()) continue;
      const Vec3f root = groom.positions()[groom.offsets()[c]];
      const auto distance = [&](int g) {
        return (guides.positions()[guides.offsets()[g]] - root).norm();
      };
      double sum = 0.0;
      for (std::size_t i = 0; i < w.size(); ++i) {
        sum += w[i];
        EXPECT_GT(w[i], 0.0f);
        if (i == 0) continue;
        // Highest weight first: nearest first for the kernels that fall with distance (equal
        // uniform weights are listed by guide index).
        if (kernel == WeightKernel::Uniform) {
          EXPECT_FLOAT_EQ(w[i], w[0]) << "curve " << c;
          EXPECT_LT(ids[i - 1], ids[i]) << "curve " << c;
        } else {
          EXPECT_LE(distance(ids[i - 1]), distance(ids[i])) << "curve " << c;
          EXPECT_LE(w[i], w[i - 1]) << "curve " << c;
          if (distance(ids[i]) > distance(ids[i - 1]) * 1.001f) {
            EXPECT_LT(w[i], w[i - 1]) << "curve " << c << ": a farther guide weighs as much";
          }
        }
      }
      EXPECT_NEAR(sum, 1.0, 1e-6) << "curve " << c;
      // The nearest of all guides is among them, and first (but for uniform weights), whenever
      // it passes the strict criteria (these guides share the curves' direction and lengths).
      int nearest = 0;
      for (int g = 1; g < guides.curves_num(); ++g) {
        if (distance(g) < distance(nearest)) nearest = g;
      }
      if (capture.iteration[c] == 0) {
        ++checked;
        nearest_first += std::find(ids.begin(), ids.end(), nearest) != ids.end() &&
                                 (kernel == WeightKernel::Uniform || ids[0] == nearest)
                             ? 1
                             : 0;
      }
    }
    // A strictly captured curve may still skip its nearest guide when that guide is too short
    // for it (min_length_ratio); in this patch that is rare.
    EXPECT_GT(nearest_first, checked * 9 / 10) << "the nearest guide is not favoured";
  }
}

TEST(Capture, ShepardWeightsMatchTheFormula) {
  // Distances 0.25 and 0.5, a third candidate at 0.75 did not fit (max_guides 2): R' = 0.75.
  const CurveSet guides = straight_curves({{{0.25f, 0, 0}, {0.25f, 0, 1}},
                                           {{-0.5f, 0, 0}, {-0.5f, 0, 1}},
                                           {{0, 0.75f, 0}, {0, 0.75f, 1}}});
  const CurveSet groom = straight_curves({{{0, 0, 0}, {0, 0, 1}}});
  Params p = one_pass();
  p.max_guides = 2;
  p.weight_kernel = WeightKernel::Shepard;
  const Capture capture = capture_guides(groom, guides, p);
  const auto w1 = [](double d) { return std::pow((0.75 - d) / (0.75 * d), 2.0); };
  const double expected0 = w1(0.25) / (w1(0.25) + w1(0.5));
  ASSERT_EQ(capture.guides_of(0)[0], 0);
  EXPECT_NEAR(capture.weights_of(0)[0], expected0, 1e-6);
}

TEST(Capture, ACurveOnAGuideTakesOnlyThatGuide) {
  const CurveSet guides = test::patch_guides(4, 10, 3.0f, 3);
  const std::vector<int> pick{5};
  const CurveSet groom = guides.subset(pick);
  const Capture capture = capture_guides(groom, guides, Params());
  ASSERT_EQ(capture.guides_of(0).size(), 1u);
  EXPECT_EQ(capture.guides_of(0)[0], 5);
  EXPECT_EQ(capture.weights_of(0)[0], 1.0f);
}

/// Three curves that three passes capture one by one: guide 0 is within the strict radius of
/// curve 0; curve 1 leans 1 rad; curve 2 reaches both guides only with the relaxed radius.
struct ThreePassScene {
  CurveSet guides = straight_curves({{{0, 0, 0}, {0, 0, 1}}, {{5, 0, 0}, {5, 0, 1}}});
  CurveSet groom = straight_curves({{{0.2f, 0, 0}, {0.2f, 0, 1}},
                                    {{-0.2f, 0, 0}, {-0.2f + std::sin(1.0f), 0, std::cos(1.0f)}},
                                    {{2.5f, 2.5f, 0}, {2.5f, 2.5f, 1}}});
  Params p = [] {
    Params p;
    p.radius_mode = RadiusMode::Explicit;
    p.radius = 1.0;
    p.radius_scale = 1.0;
    p.radius_scale_relaxed = 4.0;
    p.iterations = 3;
    return p;
  }();
};

TEST(Capture, LaterPassesCaptureWhatTheStrictPassMissed) {
  ThreePassScene scene;
  const CurveSet& guides = scene.guides;
  const CurveSet& groom = scene.groom;
  Params& p = scene.p;
  CaptureStats stats;
  const Capture capture = capture_guides(groom, guides, p, &stats);
  EXPECT_EQ(capture.iteration[0], 0);
  EXPECT_EQ(capture.iteration[1], 1);  // max_angle 0.5 -> 1.03 at the middle pass
  EXPECT_EQ(capture.iteration[2], 2);  // radius 4 reaches both guides only in the last pass
  EXPECT_EQ(stats.per_iteration, (std::vector<int>{1, 1, 1}));
  p.iterations = 1;
  const Capture strict = capture_guides(groom, guides, p);
  EXPECT_FALSE(strict.is_captured(1));
  EXPECT_FALSE(strict.is_captured(2));
  EXPECT_EQ(strict.uncaptured[2], Uncaptured::NoCandidate);
}

TEST(Capture, ComputedRadiusFollowsGuideSpacing) {
  // Guides 1 apart: h = 1 at a guide root; radius 1.5 reaches the 8 neighbours (1 and sqrt 2).
  const CurveSet guides = test::patch_guides(5, 8, 3.0f, 1);
  const std::vector<int> centre{12};
  const CurveSet groom = guides.subset(centre);
  Params p;
  p.iterations = 1;
  p.weight_kernel = WeightKernel::Uniform;
  p.max_guides = 16;
  p.max_angle = std::numbers::pi;
  p.min_length_ratio = 0.0;
  const Capture capture = capture_guides(groom, guides, p);
  EXPECT_EQ(guides_of(capture, 0), (std::vector<int>{6, 7, 8, 11, 12, 13, 16, 17, 18}));
}

TEST(Capture, DegenerateCurvesAndGuides) {
  std::vector<int> counts{1, 3};
  CurveSet groom(counts);
  groom.positions_for_write()[1] = Vec3f(0, 0, 0);
  groom.positions_for_write()[2] = Vec3f(0, 0, 1);
  groom.positions_for_write()[3] = Vec3f(0, 0, 0);  // root == tip
  const CurveSet guides = straight_curves({{{0, 0, 0}, {0, 0, 0}}, {{0.1f, 0, 0}, {0.1f, 0, 1}}});
  CaptureStats stats;
  const Capture capture = capture_guides(groom, guides, Params(), &stats);
  EXPECT_EQ(capture.uncaptured[0], Uncaptured::Degenerate);
  EXPECT_EQ(capture.uncaptured[1], Uncaptured::Degenerate);
  EXPECT_EQ(stats.degenerate, 2);
  EXPECT_TRUE(capture.guide_degenerate[0]);
  ASSERT_FALSE(stats.warnings.empty());
  EXPECT_NE(stats.warnings[0].find("degenerate guides"), std::string::npos);
}

TEST(Capture, ExistingAttributesAreHonouredAndValidated) {
  const CurveSet guides = test::patch_guides(3, 6, 2.0f, 5);
  CurveSet groom = test::patch_groom(3, 3, 6, 2.0f, 9);
  groom.curve_attributes()
      .add("guides", AttrType::Int32, 1, true)
      .set_arrays<std::int32_t>({0, 2, 2, 4}, {4, 4, 1, 2});
  groom.curve_attributes()
      .add("weights", AttrType::Float32, 1, true)
      .set_arrays<float>({0, 2, 2, 4}, {0.5f, 1.5f, 3.0f, 1.0f});
  CaptureStats stats;
  const Capture capture = capture_guides(groom, guides, Params(), &stats);
  EXPECT_TRUE(stats.from_attributes);
  ASSERT_EQ(capture.guides_of(0).size(), 1u);  // duplicates summed
  EXPECT_EQ(capture.weights_of(0)[0], 1.0f);
  EXPECT_FALSE(capture.is_captured(1));  // empty arrays: uncaptured
  EXPECT_EQ(capture.guides_of(2)[0], 1);
  EXPECT_FLOAT_EQ(capture.weights_of(2)[0], 0.75f);  // renormalised, with a warning
  EXPECT_EQ(capture.iteration[0], 0);
  EXPECT_FALSE(stats.warnings.empty());

  CurveSet bad = groom;
  bad.curve_attributes().find_for_write("guides")->set_arrays<std::int32_t>({0, 2, 2, 4},
                                                                            {4, 9, 1, 2});
  try {
    capture_guides(bad, guides, Params());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("curve 0"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("guide 9"), std::string::npos) << e.what();
  }
  bad = groom;
  bad.curve_attributes().find_for_write("weights")->set_arrays<float>({0, 2, 2, 4},
                                                                      {0.5f, 0.5f, -1.0f, 1.0f});
  EXPECT_THROW(capture_guides(bad, guides, Params()), InputError);
}

TEST(Capture, WritesAndReadsBackItsAttributes) {
  const CurveSet guides = test::patch_guides(5, 8, 3.0f, 2);
  CurveSet groom = test::patch_groom(5, 200, 10, 3.0f, 4);
  const Capture first = capture_guides(groom, guides, Params());
  write_capture_attributes(first, groom);
  CaptureStats stats;
  const Capture second = capture_guides(groom, guides, Params(), &stats);
  EXPECT_TRUE(stats.from_attributes);
  EXPECT_EQ(second.guide_ids, first.guide_ids);
  EXPECT_EQ(second.weights, first.weights);
}

TEST(Capture, ReadBackKeepsThePassOfEachCurve) {
  // SPEC §2: the groom's own capture_iteration survives a stored capture (passes 0, 1, 2).
  ThreePassScene scene;
  const CurveSet& guides = scene.guides;
  CurveSet& groom = scene.groom;
  const Params& p = scene.p;
  const Capture first = capture_guides(groom, guides, p);
  ASSERT_EQ(first.iteration, (std::vector<int>{0, 1, 2}));
  write_capture_attributes(first, groom);
  CaptureStats stats;
  const Capture second = capture_guides(groom, guides, p, &stats);
  EXPECT_TRUE(stats.from_attributes);
  EXPECT_EQ(second.iteration, first.iteration);
  EXPECT_EQ(stats.per_iteration, (std::vector<int>{1, 1, 1}));
  // Without the attribute, a read capture is pass 0.
  groom.curve_attributes().remove("capture_iteration");
  EXPECT_EQ(capture_guides(groom, guides, p).iteration, (std::vector<int>{0, 0, 0}));
}

}  // namespace
}  // namespace hair
