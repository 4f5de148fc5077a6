#include "hair/skin.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "hair/node.h"
#include "patch_scene.h"

namespace hair {
namespace {

/// A flat grid of quads in z = 0 over [0, n] x [0, n], optionally split into triangles.
Mesh grid(int n, bool triangles) {
  std::vector<Vec3f> p;
  for (int y = 0; y <= n; ++y) {
    for (int x = 0; x <= n; ++x) p.emplace_back(float(x), float(y), 0.0f);
  }
  std::vector<int> offsets{0}, corners;
  const auto at = [&](int x, int y) { return y * (n + 1) + x; };
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      if (triangles) {
        corners.insert(corners.end(), {at(x, y), at(x + 1, y), at(x + 1, y + 1)});
        offsets.push_back(static_cast<int>(corners.size()));
        corners.insert(corners.end(), {at(x, y), at(x + 1, y + 1), at(x, y + 1)});
      } else {
        corners.insert(corners.end(), {at(x, y), at(x + 1, y), at(x + 1, y + 1), at(x, y + 1)});
      }
      offsets.push_back(static_cast<int>(corners.size()));
    }
  }
  return Mesh(std::move(p), std::move(offsets), std::move(corners));
}

CurveSet strands_at(const std::vector<Vec3f>& roots) {
  std::vector<int> counts(roots.size(), 5);
  CurveSet c(counts);
  for (std::size_t i = 0; i < roots.size(); ++i) {
    for (int j = 0; j < 5; ++j)
      c.positions_for_write()[i * 5 + j] = roots[i] + Vec3f(0.1f * j, 0, 0.5f * j);
  }
  return c;
}

TEST(Skin, BindsRootsToTheClosestPointWithHoudiniPrimuv) {
  const Mesh quads = grid(4, false);
  const CurveSet groom = strands_at({{1.25f, 2.5f, 0.3f}, {3.9f, 0.2f, -0.1f}});
  const SkinBinding b = bind_roots(groom, quads);
  EXPECT_EQ(b.prim[0], 2 * 4 + 1);  // row 2, column 1
  EXPECT_NEAR(b.uv[0].x(), 0.25f, 1e-5f);
  EXPECT_NEAR(b.uv[0].y(), 0.5f, 1e-5f);
  EXPECT_LT((skin_attachment_point(quads, quads.positions(), b, 1) - Vec3f(3.9f, 0.2f, 0)).norm(),
            1e-5f);
  const Mesh tris = grid(4, true);
  const SkinBinding t = bind_roots(groom, tris);
  for (int c = 0; c < 2; ++c) {
    const Vec3f root = groom.positions()[groom.points(c).start];
    EXPECT_LT(
        (skin_attachment_point(tris, tris.positions(), t, c) - Vec3f(root.x(), root.y(), 0)).norm(),
        1e-5f);
  }
}

TEST(Skin, UncapturedCurvesRideARigidlySpinningSkinWithItsVelocity) {
  const Mesh skin = grid(6, true);
  // Guides far away: no curve is captured, all ride the skin.
  const CurveSet guides = test::transformed(test::patch_guides(2, 6, 2.0f, 1),
                                            Eigen::Matrix3f::Identity(), Vec3f(100, 100, 0));
  const CurveSet groom = strands_at({{1.3f, 2.2f, 0.0f}, {4.5f, 5.1f, 0.0f}, {2.5f, 0.5f, 0.0f}});
  Params p;
  p.uncaptured = UncapturedMode::Skin;
  p.radius_mode =
      RadiusMode::Explicit;  // the computed radius grows with the distance to the guides
  p.radius = 1.0;
  const NodeSetup setup = setup_node(groom, guides, &skin, p);
  ASSERT_EQ(setup.skin_curves.size(), 3u);
  // Skin and guides spin about the z axis through c at w; the guides carry v so the velocity
  // pass runs.
  const Vec3f c(3, 3, 0);
  const float omega = 0.8f, t = 0.4f;
  const Eigen::Matrix3f r = Eigen::AngleAxisf(omega * t, Vec3f::UnitZ()).toRotationMatrix();
  const Vec3f w(0, 0, omega);
  std::vector<Vec3f> skin_anim, skin_v;
  for (const Vec3f& x : skin.positions()) {
    skin_anim.push_back(c + r * (x - c));
    skin_v.push_back(w.cross(skin_anim.back() - c));
  }
  CurveSet anim = test::transformed(guides, r, c - r * c);
  std::vector<float> gv;
  for (const Vec3f& x : anim.positions()) {
    const Vec3f v = w.cross(x - c);
    gv.insert(gv.end(), {v.x(), v.y(), v.z()});
  }
  anim.point_attributes().add("v", AttrType::Float32, 3).set_values(std::move(gv));
  FrameWorkspace ws;
  FrameResult result;
  cook_frame(setup, groom, guides, anim, &skin, skin_anim, ws, result, skin_v);
  ASSERT_EQ(result.velocity, VelocityMode::Backward);
  const auto positions = result.deformed.positions();
  const auto v = result.deformed.point_attributes().find("v")->values<float>();
  for (int i = 0; i < result.deformed.points_num(); ++i) {
    const Vec3f expected_p = c + r * (groom.positions()[i] - c);
    EXPECT_LT((positions[i] - expected_p).norm(), 1e-5f) << "point " << i;
    const Vec3f expected_v = w.cross(expected_p - c);
    const Vec3f got(v[3 * i], v[3 * i + 1], v[3 * i + 2]);
    EXPECT_LT((got - expected_v).norm(), 1e-4f * (1.0f + expected_v.norm())) << "point " << i;
  }
  // Without skin velocities the curves get v = 0 and a warning says so.
  cook_frame(setup, groom, guides, anim, &skin, skin_anim, ws, result);
  const auto v0 = result.deformed.point_attributes().find("v")->values<float>();
  for (const float x : v0) EXPECT_EQ(x, 0.0f);
  ASSERT_FALSE(result.warnings.empty());
  EXPECT_NE(result.warnings.back().find("skin"), std::string::npos);
}

}  // namespace
}  // namespace hair
