/// \file
/// Displacement (SPEC §3, §5): every captured curve follows its blended guide — `translate`,
/// `swing_pinned` or `swing_slide` — then root attachment, follow-the-leader length
/// preservation and guide tightening. `bind_groom` runs once (per point rest arc length and
/// offset from the blended rest guide); `deform_groom` runs per frame, parallel over curves,
/// allocation-free after the first frame and bit-identical for any thread count.
#pragma once

#include <cstdint>

#include <span>
#include <string_view>
#include <vector>

#include "hair/capture.h"
#include "hair/guides.h"
#include "hair/large_pages.h"
#include "hair/velocity.h"

namespace hair {

/// Per groom point and curve rest quantities, computed once.
///
/// The per point arrays are stored in the order deform_groom visits the curves (`visits`), not in
/// the groom's: along a Morton curve of the roots, so that curves deformed one after another lie
/// side by side on the scalp and read the same guides while they are still in cache. Curve c's
/// points are [first[c], first[c] + n) of them; use arc_lengths(c) and offsets(c). What the
/// per-frame loop reads in visit order is on large pages (large_pages.h).
struct Binding {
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
  /// Per curve: index of its first point in arc_length and offset.
  std::vector<int> first;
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

/// Computes the binding of `groom_rest` to the rest guides through `capture`.
Binding bind_groom(const CurveSet& groom_rest, const Capture& capture, const GuideRest& guides,
                   const Params& params);

struct DeformStats {
  /// Largest |segment length - rest segment length| / rest segment length over the output.
  double max_segment_error = 0.0;
  /// Largest distance a point was moved by guide tightening.
  double max_tightening_move = 0.0;
};

/// What deform_groom reads: the rest groom with its capture and binding, the guides at rest
/// and in this frame's state, the parameters, and optionally per curve the animated skin
/// attachment point its root is moved to (`root_targets`, SPEC §5.1) and the guides' motion
/// (SPEC §6; a mode of None counts as none).
struct DeformInputs {
  const CurveSet& groom_rest;
  const Capture& capture;
  const Binding& binding;
  const GuideRest& guides;
  const GuideState& anim;
  const Params& params;
  std::span<const Vec3f> root_targets = {};
  const GuideMotion* motion = nullptr;
};

/// Where deform_groom writes: the positions of every groom point (`groom_rest.points_num()`;
/// uncaptured curves at rest) and, with motion, the velocities and (when the guides had `accel`
/// and the span is not empty) the accelerations; uncaptured curves get zero. The quality
/// statistics are measured only when `stats` is given (a square root and a division per point).
struct DeformOutputs {
  std::span<Vec3f> positions;
  std::span<Vec3f> velocity = {};
  std::span<Vec3f> acceleration = {};
  DeformStats* stats = nullptr;
};

/// SPEC §3–§6 for every curve: the blended guide, displacement in the mode, root attachment,
/// length preservation, tightening, and velocity transport.
void deform_groom(const DeformInputs& in, const DeformOutputs& to);

/// The instruction set of the per-curve blend of the untwisted case: "avx512" or "avx2" when the
/// CPU has it, else "generic" (HAIR_SIMD=generic, avx2 or avx512 in the environment picks one).
/// All give bit-identical results, so output does not depend on the machine.
const char* blend_kernel_name();
/// Selects the blend by name ("generic", "avx2", "avx512", "auto"); false when it cannot run on
/// this CPU. For comparisons and tests; not thread-safe against a running deform_groom.
bool use_blend_kernel(std::string_view name);

/// The blended guide of one curve, sampled at its points (for debug output and tests):
/// positions at rest and in `anim`, and per point whether any guide was read past its tip.
struct BlendedGuide {
  std::vector<Vec3f> rest;
  std::vector<Vec3f> anim;
  std::vector<std::uint8_t> extended;
};
BlendedGuide blended_guide(const Capture& capture, const Binding& binding, const GuideRest& guides,
                           const GuideState& anim, const CurveSet& groom_rest, int curve_i);

}  // namespace hair
