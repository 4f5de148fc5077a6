#include "hair/deform.h"

#include <gtest/gtest.h>

#include <cstring>
#include <numbers>

#include "../src/binding_layout.h"
#include "../src/parallel.h"
#include "hair/skin.h"
#include "patch_scene.h"

namespace hair {
namespace {

/// Everything needed to deform a patch scene.
struct Rig {
  CurveSet guides;
  CurveSet groom;
  Params params;
  Capture capture;
  GuideRest rest;
  Binding binding;

  Rig(CurveSet g, CurveSet c, Params p) : guides(std::move(g)), groom(std::move(c)), params(p) {
    capture = capture_guides(groom, guides, params);
    rest = prepare_guides_rest(guides, capture, params);
    binding = bind_groom(groom, capture, rest, params);
  }

  std::vector<Vec3f> deform(const CurveSet& anim, DeformStats* stats = nullptr) const {
    GuideState state;
    prepare_guides_anim(rest, anim, params, state);
    std::vector<Vec3f> out(groom.points_num());
    deform_groom({groom, capture, binding, rest, state, params},
                 {.positions = out, .stats = stats});
    return out;
  }
};

Rig patch_rig(Params p, std::uint32_t seed = 3) {
  return Rig(test::patch_guides(6, 16, 4.0f, seed), test::patch_groom(6, 400, 24, 4.0f, seed + 100),
             p);
}

double max_error(std::span<const Vec3f> a, std::span<const Vec3f> b) {
  double e = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) e = std::max(e, double((a[i] - b[i]).norm()));
  return e;
}

const DeformMode kModes[] = {DeformMode::Translate, DeformMode::SwingPinned,
                             DeformMode::SwingSlide};

CurveSet bent(const CurveSet& guides, float amount);

// The binding keeps each point's guide segment (its rest parameter's, the same every frame)
// when every guide has at most 257 points. Those must be the segments (u[a] <= u < u[a + 1],
// the last segment for u past it) and give the bits of looking them up per frame, with every
// kernel; guides of 300 points are looked up. A guide with a repeated point is one whose
// lookup walks.
TEST(Binding, BoundSegmentsAreTheSegmentsAndGiveTheBitsOfTheLookup) {
  for (const int guide_points : {16, 120, 300}) {
    SCOPED_TRACE("guides of " + std::to_string(guide_points) + " points");
    CurveSet guides = test::patch_guides(6, guide_points, 4.0f, 7);
    guides.positions_for_write()[5] = guides.positions()[4];
    for (const DeformMode mode : kModes) {
      Params p;
      p.mode = mode;
      const Rig rig(guides, test::patch_groom(6, 300, 24, 4.5f, 8), p);
      const Binding::Layout& b = rig.binding.layout();
      ASSERT_EQ(b.segments.empty(), guide_points > 257);
      int checked = 0;
      for (const Binding::Layout::Visit& v : b.visits) {
        if (b.segments.empty()) break;
        const int row = (v.points + 15) / 16 * 16;
        for (int i = 0; i < v.guides; ++i) {
          const int g = b.guide_ids[v.guides_first + i];
          const IndexRange gp = rig.rest.points(g);
          const float* u = rig.rest.u.data() + gp.start;
          const int last = gp.size - 1;
          for (int j = 0; j < row; ++j) {
            const int a = b.segments[v.segments_first + i * row + j];
            ASSERT_LT(a, last) << "curve " << v.curve << " guide " << g << " point " << j;
            if (j >= v.points) {
              EXPECT_EQ(a, b.segments[v.segments_first + i * row + v.points - 1]);
              continue;
            }
            const double t = double(b.arc_length[v.first + j]) / rig.rest.length[g];
            EXPECT_LE(u[a], t + 1e-6) << "curve " << v.curve << " guide " << g << " point " << j;
            if (a + 1 < last)
              EXPECT_GT(u[a + 1], t - 1e-6)
                  << "curve " << v.curve << " guide " << g << " point " << j;
            ++checked;
          }
        }
      }
      if (!b.segments.empty()) EXPECT_GT(checked, 1000);
      const CurveSet anim = bent(rig.guides, 0.6f);
      Rig looked_up = rig;
      looked_up.binding.layout().segments.clear();
      for (const char* kernel : {"generic", "avx2", "avx512"}) {
        if (!use_blend_kernel(kernel)) continue;
        const std::vector<Vec3f> bound = rig.deform(anim);
        const std::vector<Vec3f> per_frame = looked_up.deform(anim);
        EXPECT_EQ(std::memcmp(bound.data(), per_frame.data(), bound.size() * sizeof(Vec3f)), 0)
            << kernel << " " << int(mode);
      }
      use_blend_kernel("auto");
    }
  }
}

TEST(Binding, VisitOrderIsAPermutationAlongTheScalp) {
  const Rig rig = patch_rig(Params{});
  const Binding::Layout& b = rig.binding.layout();
  const int curves = rig.groom.curves_num();
  ASSERT_EQ(static_cast<int>(b.visits.size()), curves);
  // Every curve once, its points a block of the per point arrays, the blocks in visit order,
  // its guides and weights the capture's.
  std::vector<int> seen(curves, 0);
  int next = 0;
  for (const Binding::Layout::Visit& v : b.visits) {
    const int c = v.curve;
    ASSERT_GE(c, 0);
    ASSERT_LT(c, curves);
    ++seen[c];
    EXPECT_EQ(b.first[c], next) << "curve " << c;
    EXPECT_EQ(v.first, next) << "curve " << c;
    EXPECT_EQ(v.points_start, rig.groom.points(c).start) << "curve " << c;
    EXPECT_EQ(v.points, rig.groom.points(c).size) << "curve " << c;
    const auto ids = rig.capture.guides_of(c);
    const auto weights = rig.capture.weights_of(c);
    ASSERT_EQ(v.guides, static_cast<int>(ids.size())) << "curve " << c;
    for (int i = 0; i < v.guides; ++i) {
      EXPECT_EQ(b.guide_ids[v.guides_first + i], ids[i]) << "curve " << c;
      EXPECT_EQ(b.guide_weights[v.guides_first + i], weights[i]) << "curve " << c;
    }
    next += v.points;
  }
  EXPECT_EQ(next, rig.groom.points_num());
  for (int c = 0; c < curves; ++c) EXPECT_EQ(seen[c], 1) << "curve " << c;
  // The patch groom's curves are in random root order; consecutive visits are much closer.
  const auto root = [&](int c) { return rig.groom.positions()[rig.groom.points(c).start]; };
  double groom_step = 0.0, visit_step = 0.0;
  for (int i = 1; i < curves; ++i) {
    groom_step += (root(i) - root(i - 1)).norm();
    visit_step += (root(b.visits[i].curve) - root(b.visits[i - 1].curve)).norm();
  }
  EXPECT_LT(visit_step, 0.25 * groom_step);
  // The arc lengths are the curve's own, wherever they are stored.
  for (int c = 0; c < curves; ++c) {
    const IndexRange pts = rig.groom.points(c);
    double arc = 0.0;
    for (int j = 1; j < pts.size; ++j) {
      arc +=
          (rig.groom.positions()[pts.start + j] - rig.groom.positions()[pts.start + j - 1]).norm();
      ASSERT_NEAR(b.arc_lengths(c)[j], arc, 1e-4) << "curve " << c << " point " << j;
    }
  }
}

/// The binding with its visits in reverse order and every array laid out again for it.
Binding reversed_visits(const Binding& binding) {
  Binding reversed = binding;
  const Binding::Layout& b = binding.layout();
  Binding::Layout& r = reversed.layout();
  r.visits.assign(b.visits.rbegin(), b.visits.rend());
  r.arc_length.clear();
  r.offset.clear();
  r.guide_ids.clear();
  r.guide_weights.clear();
  for (Binding::Layout::Visit& v : r.visits) {
    const int first = static_cast<int>(r.arc_length.size());
    const int guides_first = static_cast<int>(r.guide_ids.size());
    r.arc_length.insert(r.arc_length.end(), b.arc_length.begin() + v.first,
                        b.arc_length.begin() + v.first + v.points);
    r.offset.insert(r.offset.end(), b.offset.begin() + v.first,
                    b.offset.begin() + v.first + v.points);
    r.guide_ids.insert(r.guide_ids.end(), b.guide_ids.begin() + v.guides_first,
                       b.guide_ids.begin() + v.guides_first + v.guides);
    r.guide_weights.insert(r.guide_weights.end(), b.guide_weights.begin() + v.guides_first,
                           b.guide_weights.begin() + v.guides_first + v.guides);
    v.first = first;
    v.guides_first = guides_first;
    r.first[v.curve] = first;
  }
  return reversed;
}

TEST(Deform, ResultDoesNotDependOnTheVisitOrder) {
  for (const DeformMode mode : kModes) {
    Params p;
    p.mode = mode;
    p.tightening = mode == DeformMode::SwingPinned ? 0.5 : 0.0;
    const Rig rig = patch_rig(p);
    const Eigen::Matrix3f turn =
        Eigen::AngleAxisf(0.4f, Vec3f(0.3f, 1.0f, 0.2f).normalized()).toRotationMatrix();
    const CurveSet anim = test::transformed(rig.guides, turn, Vec3f(0.5f, -1.0f, 2.0f));
    GuideState state;
    prepare_guides_anim(rig.rest, anim, rig.params, state);
    const Binding reversed = reversed_visits(rig.binding);
    std::vector<Vec3f> a(rig.groom.points_num()), b(rig.groom.points_num());
    deform_groom({rig.groom, rig.capture, rig.binding, rig.rest, state, rig.params}, {a});
    deform_groom({rig.groom, rig.capture, reversed, rig.rest, state, rig.params}, {b});
    ASSERT_EQ(0, std::memcmp(a.data(), b.data(), a.size() * sizeof(Vec3f))) << "mode " << int(mode);
  }
}

TEST(Deform, RestGuidesGiveTheRestGroom) {
  for (const DeformMode mode : kModes) {
    for (const Extrapolation ex : {Extrapolation::Linear, Extrapolation::Polynomial}) {
      Params p;
      p.mode = mode;
      p.extrapolation = ex;
      const Rig rig = patch_rig(p);
      const auto out = rig.deform(rig.guides);
      EXPECT_LT(max_error(out, rig.groom.positions()), 2e-5) << int(mode) << " " << int(ex);
    }
  }
}

// Both paths of the swing modes: the blend kernel, and the twisted path (guides with a
// `twist` attribute, here the same at rest and animated, so that no twist is added).
TEST(Deform, RigidMotionMovesTheGroomRigidlyInSwingModes) {
  // A rotation about a tilted axis, and a roll about the guides' own axis (z), plus translation.
  const Eigen::Matrix3f tilt =
      Eigen::AngleAxisf(0.9f, Vec3f(0.3f, -0.5f, 0.8f).normalized()).toRotationMatrix();
  const Eigen::Matrix3f roll = Eigen::AngleAxisf(1.3f, Vec3f::UnitZ()).toRotationMatrix();
  for (const bool twisted : {false, true}) {
    for (const Eigen::Matrix3f& r : {tilt, roll}) {
      for (const DeformMode mode : {DeformMode::SwingPinned, DeformMode::SwingSlide}) {
        Params p;
        p.mode = mode;
        CurveSet guides = test::patch_guides(6, 16, 4.0f, 3);
        if (twisted) {
          std::vector<float> twist(guides.points_num());
          for (std::size_t i = 0; i < twist.size(); ++i) twist[i] = 0.05f * float(i % 16);
          guides.point_attributes().add("twist", AttrType::Float32, 1).set_values(std::move(twist));
        }
        const Rig rig(guides, test::patch_groom(6, 400, 24, 4.0f, 103), p);
        const Vec3f t(3.0f, -2.0f, 5.0f);
        const auto out = rig.deform(test::transformed(rig.guides, r, t));
        const CurveSet expected = test::transformed(rig.groom, r, t);
        // 1e-5 relative to the scene size (about 6 units across).
        EXPECT_LT(max_error(out, expected.positions()), 6e-5)
            << int(mode) << (twisted ? " (twisted path)" : "");
      }
    }
  }
}

TEST(Deform, TranslateIsExactUnderTranslation) {
  Params p;
  p.mode = DeformMode::Translate;
  const Rig rig = patch_rig(p);
  const Vec3f t(0.5f, 1.5f, -2.0f);
  const auto out = rig.deform(test::transformed(rig.guides, Eigen::Matrix3f::Identity(), t));
  const CurveSet expected = test::transformed(rig.groom, Eigen::Matrix3f::Identity(), t);
  EXPECT_LT(max_error(out, expected.positions()), 1e-5);
}

/// Guides bent progressively along their length, as a simulation might.
CurveSet bent(const CurveSet& guides, float amount) {
  CurveSet out = guides;
  auto p = out.positions_for_write();
  for (int g = 0; g < out.curves_num(); ++g) {
    const IndexRange pts = out.points(g);
    const Vec3f root = p[pts.start];
    for (const int i : pts) {
      const Vec3f d = p[i] - root;
      const float a = amount * d.z() * 0.25f;
      p[i] = root + Eigen::AngleAxisf(a, Vec3f::UnitY()).toRotationMatrix() * d +
             Vec3f(0.2f * float(g % 3), 0, 0);
    }
  }
  return out;
}

TEST(Deform, SlideAndTranslateHoldEveryRestSegmentLength) {
  for (const DeformMode mode : {DeformMode::Translate, DeformMode::SwingSlide}) {
    Params p;
    p.mode = mode;
    const Rig rig = patch_rig(p);
    DeformStats stats;
    const auto out = rig.deform(bent(rig.guides, 0.8f), &stats);
    const auto rest = rig.groom.positions();
    double worst = 0.0;
    for (int c = 0; c < rig.groom.curves_num(); ++c) {
      for (const int j : rig.groom.points(c)) {
        if (j == rig.groom.points(c).first()) continue;
        const double l = (rest[j] - rest[j - 1]).norm();
        worst = std::max(worst, std::abs((out[j] - out[j - 1]).norm() - l) / l);
      }
    }
    EXPECT_LT(worst, 1e-4) << int(mode);
    EXPECT_NEAR(stats.max_segment_error, worst, 1e-5);
  }
}

// A root repeated at rest is a first segment of length 0 whose direction is zero after the
// deform too: the chain falls back (to the segment before preservation, then T_B) instead of
// dividing 0 by 0, in both compiled kernels and to the same bits.
TEST(Deform, ARepeatedRootStaysARepeatedRootUnderLengthPreservation) {
  CurveSet groom = test::patch_groom(6, 400, 24, 4.0f, 103);
  int repeated = 0;
  for (int c = 0; c < groom.curves_num(); c += 7) {
    const int j = groom.points(c).start + 1;
    groom.positions_for_write()[j] = groom.positions()[j - 1];
    ++repeated;
  }
  for (const DeformMode mode : {DeformMode::Translate, DeformMode::SwingSlide}) {
    Params p;
    p.mode = mode;
    const Rig rig(test::patch_guides(6, 16, 4.0f, 3), groom, p);
    const CurveSet anim = bent(rig.guides, 0.8f);
    std::vector<std::vector<Vec3f>> runs;
    for (const char* kernel : {"generic", "avx2", "avx512"}) {
      if (!use_blend_kernel(kernel)) continue;
      DeformStats stats;
      runs.push_back(rig.deform(anim, &stats));
      EXPECT_LT(stats.max_segment_error, 1e-4) << kernel;
    }
    use_blend_kernel("auto");
    ASSERT_FALSE(runs.empty());
    const auto& out = runs.front();
    const auto rest = groom.positions();
    int checked = 0;
    for (int c = 0; c < groom.curves_num(); ++c) {
      const IndexRange pts = groom.points(c);
      for (int j = pts.start; j < pts.one_after_last(); ++j) {
        ASSERT_TRUE(out[j].allFinite())
            << int(mode) << " curve " << c << " point " << j - pts.start;
        if (j == pts.start) continue;
        const float l = (rest[j] - rest[j - 1]).norm();
        if (l == 0.0f) {
          EXPECT_EQ(out[j], out[j - 1]) << int(mode) << " curve " << c;
          ++checked;
        } else {
          EXPECT_NEAR((out[j] - out[j - 1]).norm(), l, 1e-4 * l) << int(mode) << " curve " << c;
        }
      }
    }
    EXPECT_EQ(checked, repeated);
    for (const auto& other : runs) {
      EXPECT_EQ(std::memcmp(other.data(), out.data(), out.size() * sizeof(Vec3f)), 0) << int(mode);
    }
  }
}

TEST(Deform, ACurveThatIsAGuideFollowsItExactly) {
  Params p;
  p.mode = DeformMode::SwingPinned;
  CurveSet guides = test::patch_guides(5, 12, 3.0f, 8);
  const std::vector<int> pick{7, 12};
  const CurveSet groom = guides.subset(pick);
  const Rig rig(guides, groom, p);
  const CurveSet anim = bent(guides, 1.2f);
  const auto out = rig.deform(anim);
  for (int c = 0; c < 2; ++c) {
    const IndexRange a = anim.points(pick[c]);
    for (int j = 0; j < a.size; ++j) {
      EXPECT_LT((out[rig.groom.points(c).start + j] - anim.positions()[a.start + j]).norm(), 1e-5);
    }
  }
}

TEST(Deform, TighteningOnlyPullsPointsThatDrifted) {
  Params p;
  p.mode = DeformMode::SwingSlide;  // length preservation lets points drift from the guide
  const Rig loose = patch_rig(p);
  p.tightening = 1.0;
  const Rig tight = patch_rig(p);
  const CurveSet anim = bent(loose.guides, 1.5f);
  const auto a = loose.deform(anim);
  DeformStats stats;
  const auto b = tight.deform(anim, &stats);
  GuideState state;
  prepare_guides_anim(tight.rest, anim, tight.params, state);
  int moved = 0;
  for (int c = 0; c < tight.groom.curves_num(); ++c) {
    if (!tight.capture.is_captured(c)) continue;
    const BlendedGuide blend =
        blended_guide(tight.capture, tight.binding, tight.rest, state, tight.groom, c);
    const IndexRange pts = tight.groom.points(c);
    for (int j = 0; j < pts.size; ++j) {
      const float d_rest = tight.binding.offsets(c)[j].norm();
      const float d_before = (a[pts.start + j] - blend.anim[j]).norm();
      // Points within rounding of their rest distance may go either way.
      if (d_before < d_rest * (1.0f - 1e-5f)) {
        EXPECT_EQ(a[pts.start + j], b[pts.start + j]) << "curve " << c << " point " << j;
      } else if (d_before > d_rest * (1.0f + 1e-5f)) {
        ++moved;
        EXPECT_NEAR((b[pts.start + j] - blend.anim[j]).norm(), d_rest, 1e-4);
      }
    }
  }
  EXPECT_GT(moved, 0);
  EXPECT_GT(stats.max_tightening_move, 0.0);
}

/// One straight guide along z and one curve beside it; the curve's offset rotates by the twist.
TEST(Deform, TwistModesGiveTheSpecifiedAngles) {
  std::vector<int> gcount{11};
  CurveSet guide(gcount);
  for (int j = 0; j < 11; ++j) guide.positions_for_write()[j] = Vec3f(0, 0, 0.1f * j);  // L_B = 1
  std::vector<int> ccount{21};
  CurveSet curve(ccount);
  for (int j = 0; j < 21; ++j)
    curve.positions_for_write()[j] = Vec3f(0.1f, 0, 0.1f * j);  // L_c = 2
  const float twist = 0.8f;
  for (const TwistExtension ext :
       {TwistExtension::Extrapolate, TwistExtension::Hold, TwistExtension::Normalize}) {
    Params p;
    p.mode = DeformMode::SwingPinned;
    p.use_twist = true;
    p.twist = twist;
    p.twist_extension = ext;
    p.extrapolation = Extrapolation::Linear;
    const Rig rig(guide, curve, p);
    const auto out = rig.deform(guide);
    for (int j = 0; j < 21; ++j) {
      const float s = 0.1f * j;
      float f = 0.0f;
      switch (ext) {
        case TwistExtension::Extrapolate:
          f = s / 1.0f;
          break;
        case TwistExtension::Hold:
          f = std::min(s, 1.0f);
          break;
        case TwistExtension::Normalize:
          f = s / 2.0f;
          break;
      }
      const float angle = std::atan2(out[j].y(), out[j].x());
      float expected = std::remainder(twist * f, 2.0f * std::numbers::pi_v<float>);
      EXPECT_NEAR(angle, expected, 2e-5) << "mode " << int(ext) << " point " << j;
      EXPECT_NEAR(out[j].z(), s, 1e-5);
    }
  }
}

TEST(Deform, SerialAndParallelAreBitIdentical) {
  Params p;
  const Rig rig(test::patch_guides(8, 16, 4.0f, 21), test::patch_groom(8, 6000, 20, 4.0f, 22), p);
  const CurveSet anim = bent(rig.guides, 0.7f);
  const auto parallel_out = rig.deform(anim);
  parallel_serial_flag() = true;
  const auto serial_out = rig.deform(anim);
  const Capture serial_capture = capture_guides(rig.groom, rig.guides, p);
  parallel_serial_flag() = false;
  ASSERT_EQ(parallel_out.size(), serial_out.size());
  EXPECT_EQ(
      std::memcmp(parallel_out.data(), serial_out.data(), parallel_out.size() * sizeof(Vec3f)), 0);
  EXPECT_EQ(serial_capture.guide_ids, rig.capture.guide_ids);
  EXPECT_EQ(serial_capture.weights, rig.capture.weights);
}

TEST(Deform, RootsFollowTheirSkinTargets) {
  Params p;
  const Rig rig = patch_rig(p);
  GuideState state;
  const CurveSet anim = bent(rig.guides, 0.5f);
  prepare_guides_anim(rig.rest, anim, p, state);
  std::vector<Vec3f> targets(rig.groom.curves_num());
  for (int c = 0; c < rig.groom.curves_num(); ++c) {
    targets[c] = rig.groom.positions()[rig.groom.points(c).start] + Vec3f(0, 0, 0.25f);
  }
  std::vector<Vec3f> out(rig.groom.points_num());
  deform_groom({rig.groom, rig.capture, rig.binding, rig.rest, state, p, targets}, {out});
  for (int c = 0; c < rig.groom.curves_num(); ++c) {
    if (!rig.capture.is_captured(c)) continue;
    EXPECT_LT((out[rig.groom.points(c).start] - targets[c]).norm(), 1e-6);
  }
}

}  // namespace
}  // namespace hair
