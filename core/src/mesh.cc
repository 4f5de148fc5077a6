#include "hair/mesh.h"

namespace hair {

Mesh::Mesh(std::vector<Vec3f> positions, std::vector<int> face_offsets,
           std::vector<int> corner_points)
    : positions_(std::move(positions)),
      face_offsets_(std::move(face_offsets)),
      corner_points_(std::move(corner_points)) {
  HAIR_CHECK(!face_offsets_.empty());
  HAIR_CHECK_EQ(face_offsets_.front(), 0);
  HAIR_CHECK_EQ(face_offsets_.back(), static_cast<int>(corner_points_.size()));
  for (std::size_t f = 1; f < face_offsets_.size(); ++f) {
    HAIR_CHECK_GE(face_offsets_[f] - face_offsets_[f - 1], 3);
  }
  for (const int p : corner_points_) HAIR_CHECK(p >= 0 && p < points_num());
  point_attributes_.resize(points_num());
  corner_attributes_.resize(corners_num());
  face_attributes_.resize(faces_num());
}

}  // namespace hair
