// Golden baselines: small scenes deformed in every mode, their output (P, v, accel) stored as
// Houdini .geo in tests/golden/ and compared within 1e-5 of each curve's length (v and accel
// within 1e-4 of the largest speed / acceleration of the scene). A change of behaviour shows up
// as a failing test and, once the files are regenerated, as a reviewed diff of the .geo text.
//
// Regenerate (after a deliberate change of behaviour):
//   HAIR_UPDATE_GOLDEN=1 build/test/tests/core_tests --gtest_filter='Golden.*'
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "hair/io/formats.h"
#include "hair/node.h"
#include "hair/scene/demo_scene.h"
#include "test_data.h"

namespace hair {
namespace {

namespace fs = std::filesystem;

struct GoldenScene {
  CurveSet groom, guides_rest, guides_anim;
};

/// The demo scene, small: 60 curves, 12 guides, frame 3 of its simulation (with v, accel).
GoldenScene demo_scene() {
  scene::DemoSceneOptions o;
  o.curves = 60;
  o.guides = 12;
  o.frames = 3;
  scene::DemoScene s = scene::make_demo_scene(o);
  return {std::move(s.groom), std::move(s.guides_rest), std::move(s.guides_anim[2])};
}

/// The TressFX ponytail's tail (data/), its first 120 strands; every eighth is a guide, bent
/// about its root by an angle growing with arc length and turned as a whole.
GoldenScene ponytail_scene() {
  const CurveSet tail = io::read_curves(test::data_path("tressfx_ponytail/tail.tfx"));
  std::vector<int> strands, guides;
  for (int c = 0; c < 120; ++c) strands.push_back(c);
  for (int c = 0; c < 120; c += 8) guides.push_back(c);
  GoldenScene g{tail.subset(strands), tail.subset(guides), tail.subset(guides)};
  auto p = g.guides_anim.positions_for_write();
  const Eigen::Matrix3f turn =
      Eigen::AngleAxisf(0.4f, Vec3f(0.2f, 1.0f, 0.1f).normalized()).toRotationMatrix();
  for (int c = 0; c < g.guides_rest.curves_num(); ++c) {
    const IndexRange pts = g.guides_rest.points(c);
    const Vec3f root = g.guides_rest.positions()[pts.start];
    for (int j = 0; j < pts.size; ++j) {
      const float f = float(j) / float(pts.size - 1);
      const Eigen::Matrix3f bend =
          Eigen::AngleAxisf(0.8f * f * f, Vec3f::UnitX()).toRotationMatrix();
      p[pts.start + j] = turn * (root + bend * (g.guides_rest.positions()[pts.start + j] - root)) +
                         Vec3f(0.5f, -1.0f, 0.25f);
    }
  }
  return g;
}

/// The outputs of one cook as a .geo-ready geometry: curves with P (and v, accel).
io::Geometry cook(const GoldenScene& s, DeformMode mode) {
  Params p;
  p.mode = mode;
  const NodeSetup setup = setup_node(s.groom, s.guides_rest, nullptr, p);
  FrameWorkspace ws;
  FrameResult r;
  cook_frame(setup, s.groom, s.guides_rest, s.guides_anim, nullptr, {}, ws, r);
  std::vector<int> counts;
  for (int c = 0; c < r.deformed.curves_num(); ++c) counts.push_back(r.deformed.points(c).size);
  CurveSet out(counts);
  std::copy(r.deformed.positions().begin(), r.deformed.positions().end(),
            out.positions_for_write().begin());
  for (const char* name : {"v", "accel"}) {
    if (const Attribute* a = r.deformed.point_attributes().find(name))
      out.point_attributes().add(*a);
  }
  return io::from_curves(out);
}

void expect_golden(const std::string& name, const GoldenScene& s, DeformMode mode) {
  const fs::path path = fs::path(HAIR_GOLDEN_DIR) / (name + ".geo");
  const io::Geometry now = cook(s, mode);
  if (const char* update = std::getenv("HAIR_UPDATE_GOLDEN");
      update != nullptr && *update != '\0') {
    io::write_geometry(path, now);
    std::printf("[ GOLDEN   ] wrote %s\n", path.c_str());
    return;
  }
  ASSERT_TRUE(fs::exists(path)) << path << " missing (HAIR_UPDATE_GOLDEN=1 writes it)";
  const io::Geometry golden = io::read_geometry(path);
  ASSERT_EQ(golden.prim_offsets, now.prim_offsets) << name << ": other curves or point counts";
  const CurveSet a = io::to_curves(golden, path);
  const CurveSet b = io::to_curves(now, path);
  double worst = 0.0;
  for (int c = 0; c < a.curves_num(); ++c) {
    const IndexRange pts = a.points(c);
    double length = 0.0;
    for (int j = 1; j < pts.size; ++j) {
      length += (a.positions()[pts.start + j] - a.positions()[pts.start + j - 1]).norm();
    }
    for (const int i : pts) {
      worst = std::max(worst, double((a.positions()[i] - b.positions()[i]).norm()) / length);
    }
  }
  std::printf("[ GOLDEN   ] %-22s positions: worst %.2e of the curve length\n", name.c_str(),
              worst);
  EXPECT_LT(worst, 1e-5) << name << ": positions changed";
  for (const char* attr : {"v", "accel"}) {
    const Attribute* x = a.point_attributes().find(attr);
    const Attribute* y = b.point_attributes().find(attr);
    ASSERT_EQ(x == nullptr, y == nullptr) << name << ": '" << attr << "' appears or disappears";
    if (x == nullptr) continue;
    const auto xv = x->values<float>();
    const auto yv = y->values<float>();
    double scale = 0.0, diff = 0.0;
    for (std::size_t i = 0; i < xv.size(); i += 3) {
      const Vec3f p(xv[i], xv[i + 1], xv[i + 2]);
      const Vec3f q(yv[i], yv[i + 1], yv[i + 2]);
      scale = std::max(scale, double(p.norm()));
      diff = std::max(diff, double((p - q).norm()));
    }
    std::printf("[ GOLDEN   ] %-22s %s: worst %.2e of the largest\n", name.c_str(), attr,
                diff / scale);
    EXPECT_LT(diff, 1e-4 * scale) << name << ": '" << attr << "' changed";
  }
}

const DeformMode kModes[] = {DeformMode::Translate, DeformMode::SwingPinned,
                             DeformMode::SwingSlide};
const char* kModeNames[] = {"translate", "swing_pinned", "swing_slide"};

TEST(Golden, DemoSubsetInEveryMode) {
  const GoldenScene s = demo_scene();
  for (int m = 0; m < 3; ++m) expect_golden(std::string("demo_") + kModeNames[m], s, kModes[m]);
}

TEST(Golden, PonytailSubsetInEveryMode) {
  const GoldenScene s = ponytail_scene();
  for (int m = 0; m < 3; ++m) expect_golden(std::string("ponytail_") + kModeNames[m], s, kModes[m]);
}

}  // namespace
}  // namespace hair
