/// \file
/// `Mesh`: a polygon mesh (the skin) stored as flat arrays: positions per point, and per face a
/// run of corners, each naming a point. Attributes live on points, corners (Houdini vertices),
/// faces and the detail, with the same model as curves.
#pragma once

#include <span>
#include <vector>

#include "hair/curves.h"

namespace hair {

class Mesh {
 public:
  Mesh() : face_offsets_{0} {}
  /// Builds a mesh; `face_offsets` has faces + 1 entries from 0 to `corner_points.size()`,
  /// each face has at least 3 corners and every corner names a valid point.
  Mesh(std::vector<Vec3f> positions, std::vector<int> face_offsets, std::vector<int> corner_points);

  int points_num() const { return static_cast<int>(positions_.size()); }
  int faces_num() const { return static_cast<int>(face_offsets_.size()) - 1; }
  int corners_num() const { return static_cast<int>(corner_points_.size()); }

  std::span<const Vec3f> positions() const { return positions_; }
  std::span<Vec3f> positions_for_write() { return positions_; }
  std::span<const int> face_offsets() const { return face_offsets_; }
  IndexRange face_corners(int face_i) const {
    return {face_offsets_[face_i], face_offsets_[face_i + 1] - face_offsets_[face_i]};
  }
  std::span<const int> corner_points() const { return corner_points_; }

  const AttributeSet& point_attributes() const { return point_attributes_; }
  AttributeSet& point_attributes() { return point_attributes_; }
  const AttributeSet& corner_attributes() const { return corner_attributes_; }
  AttributeSet& corner_attributes() { return corner_attributes_; }
  const AttributeSet& face_attributes() const { return face_attributes_; }
  AttributeSet& face_attributes() { return face_attributes_; }
  const AttributeSet& detail_attributes() const { return detail_attributes_; }
  AttributeSet& detail_attributes() { return detail_attributes_; }

 private:
  std::vector<Vec3f> positions_;
  std::vector<int> face_offsets_;
  std::vector<int> corner_points_;
  AttributeSet point_attributes_;
  AttributeSet corner_attributes_;
  AttributeSet face_attributes_;
  AttributeSet detail_attributes_{1};
};

}  // namespace hair
