// The node (setup_node / cook_frame) and what it writes besides the deformed curves: the
// outputs of SPEC §7 per `uncaptured` mode and the debug geometry of SPEC §8.
#include "hair/node.h"

#include <gtest/gtest.h>

#include "patch_scene.h"
#include "reference/deform_reference.h"

namespace hair {
namespace {

/// Patch guides and a groom of which some curves lie too far from every guide to be captured.
struct Scene {
  CurveSet guides = test::patch_guides(3, 8, 2.0f, 2);
  CurveSet groom = test::patch_groom(3, 60, 8, 2.0f, 3);
  Params params;
  Scene() {
    params.radius_mode = RadiusMode::Explicit;
    params.radius = 0.2;
    params.radius_scale_relaxed = params.radius_scale;
  }
};

std::vector<std::int32_t> ids_of(const CurveSet& curves) {
  const auto v = curves.curve_attributes().find("id")->values<std::int32_t>();
  return {v.begin(), v.end()};
}

TEST(Node, UncapturedCurvesGoWhereTheModeSays) {
  Scene s;
  const NodeSetup separate = setup_node(s.groom, s.guides, nullptr, s.params);
  const int uncaptured = static_cast<int>(separate.uncaptured_curves.size());
  ASSERT_GT(uncaptured, 5);
  ASSERT_LT(uncaptured, s.groom.curves_num() - 5);
  std::vector<std::int32_t> captured_ids, uncaptured_ids;
  for (int c = 0; c < s.groom.curves_num(); ++c) {
    (separate.capture.is_captured(c) ? captured_ids : uncaptured_ids).push_back(c);
  }
  // separate: output 1 the captured curves, output 2 the others (SPEC §7), both by input id.
  EXPECT_EQ(ids_of(separate.deformed_template), captured_ids);
  EXPECT_EQ(ids_of(separate.uncaptured_output), uncaptured_ids);
  // delete: in neither output, and a cooked frame has none either.
  s.params.uncaptured = UncapturedMode::Delete;
  const NodeSetup deleted = setup_node(s.groom, s.guides, nullptr, s.params);
  EXPECT_EQ(ids_of(deleted.deformed_template), captured_ids);
  EXPECT_EQ(deleted.uncaptured_output.curves_num(), 0);
  FrameWorkspace ws;
  FrameResult r;
  cook_frame(deleted, s.groom, s.guides, s.guides, nullptr, {}, ws, r);
  EXPECT_EQ(ids_of(r.deformed), captured_ids);
  EXPECT_EQ(r.uncaptured.curves_num(), 0);
  // skin without a skin is refused.
  s.params.uncaptured = UncapturedMode::Skin;
  EXPECT_THROW(setup_node(s.groom, s.guides, nullptr, s.params), InputError);
}

/// The guides of the patch moved: each bent about its root (non-rigidly).
CurveSet bent(const CurveSet& rest) {
  CurveSet out = rest;
  auto p = out.positions_for_write();
  for (int g = 0; g < rest.curves_num(); ++g) {
    const IndexRange pts = rest.points(g);
    const Vec3f root = rest.positions()[pts.start];
    for (int j = 0; j < pts.size; ++j) {
      const float f = float(j) / float(pts.size - 1);
      p[pts.start + j] = root + Eigen::AngleAxisf(0.7f * f, Vec3f::UnitX()) *
                                    (rest.positions()[pts.start + j] - root);
    }
  }
  return out;
}

TEST(Node, GuideSelectionDebugHoldsTheCurveAndItsGuidesAtRestAndDeformed) {
  Scene s;
  s.params.debug = DebugMode::GuideSelection;
  const int a = 3, b = 17;
  s.params.debug_ids = {a, b};
  const NodeSetup setup = setup_node(s.groom, s.guides, nullptr, s.params);
  ASSERT_TRUE(setup.capture.is_captured(a) || setup.capture.is_captured(b));
  const CurveSet anim = bent(s.guides);
  FrameWorkspace ws;
  FrameResult r;
  cook_frame(setup, s.groom, s.guides, anim, nullptr, {}, ws, r);
  const CurveSet& d = r.debug;
  const auto roles = d.curve_attributes().find("debug_role")->values<std::string>();
  const auto curve = d.curve_attributes().find("debug_curve")->values<std::int32_t>();
  const auto guide = d.curve_attributes().find("guide")->values<std::int32_t>();
  const auto weight = d.curve_attributes().find("weight")->values<float>();
  const auto cd = d.curve_attributes().find("Cd")->values<float>();
  int piece = 0;
  for (const int c : {a, b}) {
    // The curve itself, deformed, white.
    ASSERT_LT(piece, d.curves_num());
    EXPECT_EQ(roles[piece], "curve");
    EXPECT_EQ(curve[piece], c);
    EXPECT_EQ(guide[piece], -1);
    EXPECT_EQ(Vec3f(cd[3 * piece], cd[3 * piece + 1], cd[3 * piece + 2]), Vec3f(1, 1, 1));
    for (int j = 0; j < d.points(piece).size; ++j) {
      EXPECT_EQ(d.positions()[d.points(piece).start + j],
                ws.positions[s.groom.points(c).start + j]);
    }
    ++piece;
    // Each captured guide at rest (dark blue) and deformed (dark red), with its weight.
    const auto ids = setup.capture.guides_of(c);
    const auto weights = setup.capture.weights_of(c);
    for (std::size_t i = 0; i < ids.size(); ++i) {
      for (const bool animated : {false, true}) {
        const CurveSet& source = animated ? anim : s.guides;
        EXPECT_EQ(roles[piece], animated ? "guide_anim" : "guide_rest");
        EXPECT_EQ(curve[piece], c);
        EXPECT_EQ(guide[piece], ids[i]);
        EXPECT_EQ(weight[piece], weights[i]);
        const Vec3f colour(cd[3 * piece], cd[3 * piece + 1], cd[3 * piece + 2]);
        EXPECT_EQ(colour, animated ? Vec3f(0.5f, 0, 0) : Vec3f(0, 0, 0.5f));
        ASSERT_EQ(d.points(piece).size, source.points(ids[i]).size);
        for (int j = 0; j < d.points(piece).size; ++j) {
          EXPECT_EQ(d.positions()[d.points(piece).start + j],
                    source.positions()[source.points(ids[i]).start + j]);
        }
        ++piece;
      }
    }
  }
  EXPECT_EQ(piece, d.curves_num());
}

// The blended, extended guide of each selected curve (SPEC §8) is the reference deformer's
// blended guide of §3, at rest and animated; readings past a guide tip are marked.
TEST(Node, ExtrapolatedGuidesDebugIsTheBlendedGuide) {
  Scene s;
  s.params.debug = DebugMode::ExtrapolatedGuides;
  s.params.min_length_ratio = 0.0;
  std::vector<std::int64_t> ids;
  for (int c = 0; c < s.groom.curves_num(); c += 3) ids.push_back(c);
  s.params.debug_ids = ids;
  const NodeSetup setup = setup_node(s.groom, s.guides, nullptr, s.params);
  const CurveSet anim = bent(s.guides);
  FrameWorkspace ws;
  FrameResult r;
  cook_frame(setup, s.groom, s.guides, anim, nullptr, {}, ws, r);
  const reference::Result ref = reference::deform(s.groom, s.guides, anim, setup.capture, s.params);
  const CurveSet& d = r.debug;
  const auto roles = d.curve_attributes().find("debug_role")->values<std::string>();
  const auto curve = d.curve_attributes().find("debug_curve")->values<std::int32_t>();
  const auto extrapolated = d.point_attributes().find("extrapolated")->values<std::int32_t>();
  int pieces = 0, past_tip = 0;
  double worst = 0.0;
  for (int piece = 0; piece < d.curves_num(); ++piece) {
    const int c = curve[piece];
    ASSERT_TRUE(setup.capture.is_captured(c));
    const bool animated = roles[piece] == "blended_anim";
    EXPECT_TRUE(animated || roles[piece] == "blended_rest") << roles[piece];
    const IndexRange pts = s.groom.points(c);
    ASSERT_EQ(d.points(piece).size, pts.size);
    for (int j = 0; j < pts.size; ++j) {
      const auto& b = ref.blended[pts.start + j];
      const Vec3f x = d.positions()[d.points(piece).start + j];
      worst = std::max(worst, ((animated ? b.anim : b.rest) - x.cast<double>()).norm());
      past_tip += extrapolated[d.points(piece).start + j];
    }
    ++pieces;
  }
  int captured_selected = 0;
  for (const std::int64_t c : ids) captured_selected += setup.capture.is_captured(int(c)) ? 1 : 0;
  ASSERT_GT(captured_selected, 3);
  EXPECT_EQ(pieces, 2 * captured_selected);
  EXPECT_LT(worst, 1e-5) << "the debug guide is not the blended guide";
  EXPECT_GT(past_tip, 0)
      << "no reading past a tip is marked (the patch has curves longer than guides)";
}

}  // namespace
}  // namespace hair
