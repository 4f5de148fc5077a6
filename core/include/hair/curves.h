/// \file
/// `CurveSet`: a set of open polyline curves stored as one offsets array plus flat per-point
/// and per-curve arrays (struct of arrays). The groom, the rest guides and every frame of
/// animated guides are CurveSets. Each curve owns the contiguous points
/// `[offsets()[c], offsets()[c+1])`, root first. Building one is O(points); access is O(1).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "hair/attributes.h"

namespace hair {

using Vec3f = Eigen::Vector3f;
using Vec3d = Eigen::Vector3d;

/// A half-open range of indices [start, start + size).
struct IndexRange {
  int start = 0;
  int size = 0;

  int first() const { return start; }
  int last() const { return start + size - 1; }
  int one_after_last() const { return start + size; }

  struct Iterator {
    int i;
    int operator*() const { return i; }
    Iterator& operator++() {
      ++i;
      return *this;
    }
    bool operator!=(const Iterator& other) const { return i != other.i; }
  };
  Iterator begin() const { return {start}; }
  Iterator end() const { return {start + size}; }
};

/// Axis-aligned bounds; empty when min > max.
struct Bounds3f {
  Vec3f min = Vec3f::Constant(std::numeric_limits<float>::infinity());
  Vec3f max = Vec3f::Constant(-std::numeric_limits<float>::infinity());
  bool empty() const { return (min.array() > max.array()).any(); }
};

/// Returns the bounds of `positions` (non-finite values are skipped).
Bounds3f compute_bounds(std::span<const Vec3f> positions);

class CurveSet {
 public:
  /// An empty set (no curves, no points).
  CurveSet();
  /// Curves with the given point counts (each >= 0); positions are zero.
  explicit CurveSet(std::span<const int> points_per_curve);

  int curves_num() const { return static_cast<int>(offsets_.size()) - 1; }
  int points_num() const { return offsets_.back(); }

  /// `curves_num() + 1` point offsets, starting at 0.
  std::span<const int> offsets() const { return offsets_; }
  IndexRange points(int curve_i) const {
    return {offsets_[curve_i], offsets_[curve_i + 1] - offsets_[curve_i]};
  }

  /// `points_num()` positions.
  std::span<const Vec3f> positions() const { return positions_; }
  std::span<Vec3f> positions_for_write() { return positions_; }

  /// Attributes per point (`points_num()` elements; never contains "P"), per curve
  /// (`curves_num()`), and detail (1 element).
  const AttributeSet& point_attributes() const { return point_attributes_; }
  AttributeSet& point_attributes() { return point_attributes_; }
  const AttributeSet& curve_attributes() const { return curve_attributes_; }
  AttributeSet& curve_attributes() { return curve_attributes_; }
  const AttributeSet& detail_attributes() const { return detail_attributes_; }
  AttributeSet& detail_attributes() { return detail_attributes_; }
  /// The set of one domain; Vertex is not a CurveSet domain (vertices are points).
  const AttributeSet& attributes(AttrDomain domain) const;
  AttributeSet& attributes(AttrDomain domain);

  /// Returns the curves in `curve_indices` (in that order) with all their attributes.
  CurveSet subset(std::span<const int> curve_indices) const;

 private:
  std::vector<int> offsets_;
  std::vector<Vec3f> positions_;
  AttributeSet point_attributes_;
  AttributeSet curve_attributes_;
  AttributeSet detail_attributes_{1};
};

}  // namespace hair
