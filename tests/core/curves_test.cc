#include "hair/curves.h"

#include <gtest/gtest.h>

#include "hair/mesh.h"

namespace hair {
namespace {

TEST(Curves, OffsetsFollowPointCounts) {
  const std::vector<int> counts{3, 0, 2};
  CurveSet curves(counts);
  EXPECT_EQ(curves.curves_num(), 3);
  EXPECT_EQ(curves.points_num(), 5);
  EXPECT_EQ(curves.points(0).size, 3);
  EXPECT_EQ(curves.points(1).size, 0);
  EXPECT_EQ(curves.points(2).first(), 3);
  EXPECT_EQ(curves.point_attributes().size(), 5);
  EXPECT_EQ(curves.curve_attributes().size(), 3);
  EXPECT_EQ(curves.detail_attributes().size(), 1);
}

TEST(Curves, SubsetCopiesPointsAndAttributesInOrder) {
  const std::vector<int> counts{2, 3};
  CurveSet curves(counts);
  auto p = curves.positions_for_write();
  for (int i = 0; i < 5; ++i) p[i] = Vec3f(float(i), 0, 0);
  curves.curve_attributes().add("id", AttrType::Int32, 1).set_values<std::int32_t>({10, 20});
  curves.point_attributes().add("w", AttrType::Float32, 1).set_values<float>({0, 1, 2, 3, 4});
  const std::vector<int> pick{1, 0};
  const CurveSet sub = curves.subset(pick);
  ASSERT_EQ(sub.points_num(), 5);
  EXPECT_EQ(sub.points(0).size, 3);
  EXPECT_EQ(sub.positions()[0].x(), 2.0f);
  EXPECT_EQ(sub.positions()[3].x(), 0.0f);
  EXPECT_EQ(sub.curve_attributes().find("id")->values<std::int32_t>()[0], 20);
  EXPECT_EQ(sub.point_attributes().find("w")->values<float>()[4], 1.0f);
}

TEST(Curves, BoundsSkipNonFinitePoints) {
  const std::vector<Vec3f> pts{{1, 2, 3}, {-1, 5, NAN}, {0, -4, 1}};
  const Bounds3f b = compute_bounds(pts);
  EXPECT_EQ(b.min, Vec3f(0, -4, 1));
  EXPECT_EQ(b.max, Vec3f(1, 2, 3));
  EXPECT_TRUE(compute_bounds({}).empty());
}

TEST(Mesh, RejectsFacesWithFewerThanThreeCorners) {
  std::vector<Vec3f> pts(3, Vec3f::Zero());
  EXPECT_NO_THROW(Mesh(pts, {0, 3}, {0, 1, 2}));
  EXPECT_THROW(Mesh(pts, {0, 2}, {0, 1}), ContractError);
  EXPECT_THROW(Mesh(pts, {0, 3}, {0, 1, 3}), ContractError);
}

}  // namespace
}  // namespace hair
