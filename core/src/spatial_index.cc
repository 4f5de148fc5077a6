#include "spatial_index.h"

#include <algorithm>
#include <cmath>
#include <nanoflann.hpp>

namespace hair {

struct SpatialIndex::Tree {
  struct Adaptor {
    const std::vector<Vec3d>* points;
    std::size_t kdtree_get_point_count() const { return points->size(); }
    double kdtree_get_pt(std::size_t i, std::size_t dim) const { return (*points)[i][dim]; }
    template <class Box>
    bool kdtree_get_bbox(Box&) const {
      return false;
    }
  };
  using KdTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Adaptor>,
                                                     Adaptor, 3, std::size_t>;
  explicit Tree(const std::vector<Vec3d>& points)
      : adaptor{&points}, index(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(16)) {
    index.buildIndex();
  }
  Adaptor adaptor;
  KdTree index;
};

SpatialIndex::SpatialIndex(std::span<const Vec3d> points, std::span<const int> ids)
    : points_(points.begin(), points.end()), ids_(ids.begin(), ids.end()) {
  HAIR_CHECK_EQ(points.size(), ids.size());
  if (!points_.empty()) tree_ = std::make_unique<Tree>(points_);
}

SpatialIndex::~SpatialIndex() = default;

namespace {

void sort_neighbors(std::vector<Neighbor>& found) {
  std::sort(found.begin(), found.end(), [](const Neighbor& a, const Neighbor& b) {
    return a.distance < b.distance || (a.distance == b.distance && a.index < b.index);
  });
}

}  // namespace

void SpatialIndex::radius_search(const Vec3d& query, double radius,
                                 std::vector<Neighbor>& r_found) const {
  r_found.clear();
  if (!tree_) return;
  if (!std::isfinite(radius)) {
    for (std::size_t i = 0; i < points_.size(); ++i) {
      r_found.push_back({ids_[i], (points_[i] - query).norm()});
    }
    sort_neighbors(r_found);
    return;
  }
  std::vector<std::pair<std::size_t, double>> matches;
  const nanoflann::SearchParams params(32, 0.0f, false);
  // Squared radius, widened by a hair so that points exactly at the radius are included; the
  // exact test follows on the recomputed distance.
  tree_->index.radiusSearch(query.data(), radius * radius * (1.0 + 1e-12) + 1e-300, matches,
                            params);
  for (const auto& m : matches) {
    const double d = (points_[m.first] - query).norm();
    if (d <= radius) r_found.push_back({ids_[m.first], d});
  }
  sort_neighbors(r_found);
}

void SpatialIndex::nearest(const Vec3d& query, int k, std::vector<Neighbor>& r_found) const {
  r_found.clear();
  if (!tree_ || k <= 0) return;
  const std::size_t n = points_.size();
  std::size_t want = std::min<std::size_t>(n, static_cast<std::size_t>(k) + 8);
  for (;;) {
    std::vector<std::size_t> indices(want);
    std::vector<double> dist2(want);
    const std::size_t got =
        tree_->index.knnSearch(query.data(), want, indices.data(), dist2.data());
    r_found.clear();
    for (std::size_t i = 0; i < got; ++i) {
      r_found.push_back({ids_[indices[i]], (points_[indices[i]] - query).norm()});
    }
    sort_neighbors(r_found);
    // Deterministic only if the k-th distance is strictly below the farthest one examined (or
    // everything was examined).
    if (got < want || want == n || r_found.size() <= static_cast<std::size_t>(k) ||
        r_found[k - 1].distance < r_found.back().distance) {
      break;
    }
    want = std::min(n, want * 2);
  }
  if (r_found.size() > static_cast<std::size_t>(k)) r_found.resize(k);
}

}  // namespace hair
