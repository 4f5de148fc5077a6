// Private to hair::core: nearest-neighbour queries over a fixed set of 3D points (guide roots),
// a k-d tree from nanoflann behind a small interface so no nanoflann type reaches a header.
#pragma once

#include <memory>
#include <span>
#include <vector>

#include "hair/curves.h"

namespace hair {

struct Neighbor {
  int index;
  double distance;
};

class SpatialIndex {
 public:
  /// Indexes `points` (copied); `ids[i]` is reported for point i.
  SpatialIndex(std::span<const Vec3d> points, std::span<const int> ids);
  ~SpatialIndex();
  SpatialIndex(const SpatialIndex&) = delete;
  SpatialIndex& operator=(const SpatialIndex&) = delete;

  int size() const { return static_cast<int>(points_.size()); }

  /// All points within `radius` of `query` (inclusive), sorted by distance then id.
  void radius_search(const Vec3d& query, double radius, std::vector<Neighbor>& r_found) const;
  /// The `k` nearest points, sorted by distance then id (ties at the k-th distance are broken
  /// by id too: enough extra candidates are examined to make the result deterministic).
  void nearest(const Vec3d& query, int k, std::vector<Neighbor>& r_found) const;

 private:
  struct Tree;
  std::vector<Vec3d> points_;
  std::vector<int> ids_;
  std::unique_ptr<Tree> tree_;
};

}  // namespace hair
