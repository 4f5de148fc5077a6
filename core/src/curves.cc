#include "hair/curves.h"

#include <limits>
#include <utility>

namespace hair {

Bounds3f compute_bounds(std::span<const Vec3f> positions) {
  Bounds3f bounds;
  for (const Vec3f& p : positions) {
    if (!p.allFinite()) continue;
    bounds.min = bounds.min.cwiseMin(p);
    bounds.max = bounds.max.cwiseMax(p);
  }
  return bounds;
}

CurveSet::CurveSet() : offsets_{0} {}

CurveSet::CurveSet(std::span<const int> points_per_curve) {
  offsets_.reserve(points_per_curve.size() + 1);
  offsets_.push_back(0);
  std::int64_t total = 0;
  for (const int n : points_per_curve) {
    HAIR_CHECK_GE(n, 0);
    total += n;
    HAIR_CHECK_LE(total, std::int64_t{std::numeric_limits<int>::max()});
    offsets_.push_back(static_cast<int>(total));
  }
  positions_.assign(total, Vec3f::Zero());
  point_attributes_.resize(total);
  curve_attributes_.resize(static_cast<std::int64_t>(points_per_curve.size()));
}

const AttributeSet& CurveSet::attributes(AttrDomain domain) const {
  switch (domain) {
    case AttrDomain::Point:
      return point_attributes_;
    case AttrDomain::Primitive:
      return curve_attributes_;
    case AttrDomain::Detail:
      return detail_attributes_;
    case AttrDomain::Vertex:
      break;
  }
  HAIR_CHECK_MSG(false, "a CurveSet has no vertex domain");
  return detail_attributes_;
}

AttributeSet& CurveSet::attributes(AttrDomain domain) {
  return const_cast<AttributeSet&>(std::as_const(*this).attributes(domain));
}

CurveSet CurveSet::subset(std::span<const int> curve_indices) const {
  std::vector<int> counts;
  counts.reserve(curve_indices.size());
  std::vector<std::int64_t> point_indices;
  std::vector<std::int64_t> curve_index64;
  curve_index64.reserve(curve_indices.size());
  for (const int c : curve_indices) {
    HAIR_CHECK(c >= 0 && c < curves_num());
    counts.push_back(points(c).size);
    curve_index64.push_back(c);
    for (const int p : points(c)) point_indices.push_back(p);
  }
  CurveSet result(counts);
  for (std::size_t i = 0; i < point_indices.size(); ++i) {
    result.positions_[i] = positions_[point_indices[i]];
  }
  result.point_attributes_ = point_attributes_.gather(point_indices);
  result.curve_attributes_ = curve_attributes_.gather(curve_index64);
  result.detail_attributes_ = detail_attributes_;
  return result;
}

}  // namespace hair
