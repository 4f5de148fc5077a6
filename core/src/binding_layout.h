// Private to hair::core: the layout of a Binding (hair/deform.h) as deform_groom reads it every
// frame. Tests include it to check the layout itself.
#pragma once

#include <cstdint>
#include <vector>

#include "hair/deform.h"
#include "hair/large_pages.h"

namespace hair {

/// What Binding holds, laid out for deform_groom.
///
/// The per point arrays are stored in the order deform_groom visits the curves (`visits`), not in
/// the groom's: along a Morton curve of the roots, so that curves deformed one after another lie
/// side by side on the scalp and read the same guides while they are still in cache. Curve c's
/// points are [first[c], first[c] + n) of them; use arc_lengths(c) and offsets(c). What the
/// per-frame loop reads in visit order is on large pages (large_pages.h).
struct Binding::Layout {
  /// One curve as deform_groom visits it, with what it reads from the groom and the capture,
  /// so that the per-frame loop reads these records in sequence instead of three arrays at
  /// random.
  struct Visit {
    int curve = 0;
    /// Its points in the groom: [points_start, points_start + points).
    int points_start = 0;
    int points = 0;
    /// Index of its first point in arc_length and offset.
    int first = 0;
    /// Its guides and weights: [guides_first, guides_first + guides) of guide_ids and
    /// guide_weights, in the capture's order (0 guides: uncaptured).
    int guides_first = 0;
    int guides = 0;
    /// Index of its first entry in `segments` (guides rows of its points rounded up to 16).
    int segments_first = 0;
  };
  /// Every curve once, in visit order.
  LargeVector<Visit> visits;
  /// The capture's guide ids and weights, curve by curve in visit order.
  LargeVector<int> guide_ids;
  LargeVector<float> guide_weights;
  /// Per curve: index of its first point in arc_length and offset, and its point count.
  std::vector<int> first;
  std::vector<int> count;
  /// Per point (visit order): rest arc length from the root.
  LargeVector<float> arc_length;
  /// Per point (visit order): rest position minus the blended rest guide at the same arc length
  /// (for an uncaptured curve, its rest position).
  LargeVector<Vec3f> offset;
  /// Per visited curve and guide, each point's guide segment (the start of the segment its rest
  /// parameter falls in; the same every frame): one byte each, a row per guide of the curve's
  /// point count rounded up to 16 (padded with the last point's). Empty when a guide has more
  /// than 257 points (or the table would pass 2^31 bytes); the segments are then looked up every
  /// frame.
  LargeVector<std::uint8_t> segments;
  /// Beside each entry of `segments`, the point's fraction along that segment (clamped to
  /// [0, 1]; rest quantities too), as the kernel computes it.
  LargeVector<float> fractions;
  /// Per curve: rest length L_c and blended guide length L_B = sum w_i L_i.
  std::vector<float> curve_length;
  std::vector<float> blended_length;
  /// Points of the longest curve (sizes the per-thread buffers).
  int longest_curve = 0;

  const float* arc_lengths(int c) const { return arc_length.data() + first[c]; }
  const Vec3f* offsets(int c) const { return offset.data() + first[c]; }
};

}  // namespace hair
