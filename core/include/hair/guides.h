/// \file
/// Guide preparation (SPEC §3–4): rotation-minimising frames along every guide, the animated
/// root frame from the best-fit rotation of each guide's neighbourhood (or an `orient`
/// attribute), per-point rest->anim rotations, and the extension of each guide past its tip.
/// Rest data is computed once; the animated state once per guide per frame (parallel over
/// guides), never per curve. Curves then read guides through `sample_guide`.
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <span>
#include <string>
#include <vector>

#include "hair/capture.h"
#include "hair/curves.h"
#include "hair/params.h"

namespace hair {

using Quatf = Eigen::Quaternionf;

/// A guide's continuation past its tip in one state: x(σ) = tip + bσ + cσ² for σ >= 0, read by
/// arc length through a table of σ(e) samples (linear extensions have c = 0 and |b| = 1).
struct GuideExtension {
  Vec3f tip = Vec3f::Zero();
  Vec3f b = Vec3f::Zero();
  Vec3f c = Vec3f::Zero();
  /// The state's own guide length; the extension at u > 1 has arc length (u - 1) * length.
  float length = 0.0f;
  /// Arc length between table entries (0: no table, σ = e).
  float step = 0.0f;
  int table_offset = 0;
  int table_size = 0;
};

/// All guides at one time: per point position, unit tangent, rotation rest -> this state and
/// twist (this state minus rest, radians; empty when the guides have no `twist`); per guide its
/// extension.
struct GuideState {
  std::vector<Vec3f> positions;
  std::vector<Vec3f> tangents;
  std::vector<Quatf> rotations;
  /// Per point: rotations[k] . rotations[k+1] (1 at a guide's tip), so that the twisted path's
  /// per-curve reads can normalise an interpolated quaternion without a square root (the blend
  /// kernel of the untwisted case takes the dot product itself).
  std::vector<float> rotation_dots;
  /// Per point the position with w = the rest parameter u of the point: what the per-curve
  /// blend reads with the rotations (16 bytes each, so a guide's points share few cache lines).
  std::vector<Eigen::Vector4f> points4;
  /// The same rotations in double precision, for the finite differences of the velocity pass.
  std::vector<Eigen::Quaterniond> rotations_precise;
  std::vector<float> twist;
  std::vector<GuideExtension> extensions;
  /// Extension tables: (σ, dσ/de) pairs.
  std::vector<Eigen::Vector2f> sigma_table;

  /// Buffers of the preparation itself, kept so that later frames allocate nothing.
  std::vector<Vec3d> input_positions;
  std::vector<Quatf> input_orient;
  std::vector<float> input_twist;
  std::vector<std::vector<Eigen::Vector2f>> guide_tables;
  std::vector<std::uint8_t> flat_neighborhood;
  /// Per guide point (each guide uses its own range, whichever thread runs it).
  std::vector<Vec3d> work_positions;
  std::vector<Vec3d> work_tangents;
  std::vector<double> work_arc;
  std::vector<Eigen::Matrix3d> work_frames;
};

/// Rest data of all guides, computed once.
struct GuideRest {
  std::vector<int> offsets;
  /// Per point: rest arc length over rest length (0 at the root, 1 at the tip).
  std::vector<float> u;
  /// Per point: 1 / (u[k+1] - u[k]) (0 for zero-length segments and at the tip).
  std::vector<float> inv_du;
  /// Per guide: a table over u of segment starts and the u after each, so that the per-curve
  /// reads find a segment in one step (guide g's bins are [segment_table_offsets[g],
  /// segment_table_offsets[g + 1]); segment_walk[g]: the table is only a lower bound there).
  std::vector<int> segment_table;
  std::vector<float> segment_next;
  std::vector<int> segment_table_offsets;
  std::vector<std::uint8_t> segment_walk;
  /// Per guide: rest length; degenerate flag (no part in anything).
  std::vector<float> length;
  std::vector<std::uint8_t> degenerate;
  /// Per point: rest rotation-minimising frame (columns T, N, B).
  std::vector<Eigen::Matrix3d> frames;
  /// Per guide: frame neighbours and their mean root distance.
  std::vector<int> neighbor_offsets;
  std::vector<int> neighbors;
  std::vector<double> neighbor_spacing;
  /// Per guide: largest u a curve reads (sizes the extension tables).
  std::vector<float> max_u;
  /// Per point `orient` (x, y, z, w) at rest, when the guides carry it.
  std::vector<Quatf> orient;
  /// Per point `twist` at rest (radians), when the rest guides carry it.
  std::vector<float> twist;
  /// The rest state itself (identity rotations).
  GuideState state;

  int guides_num() const { return static_cast<int>(offsets.size()) - 1; }
  IndexRange points(int g) const { return {offsets[g], offsets[g + 1] - offsets[g]}; }
};

/// Computes the rest data. `capture` supplies frame neighbours, degenerate flags and max u.
GuideRest prepare_guides_rest(const CurveSet& guides_rest, const Capture& capture,
                              const Params& params);

/// Throws InputError naming the first guide (and point, attribute) where `guides_anim` cannot
/// be the animated state of the rest guides: other curve or point counts, non-finite `P`, `v`,
/// `accel`, `twist` or `twist_rate`, an `orient` on only one of them.
void check_guides_anim(const CurveSet& guides_rest, const CurveSet& guides_anim);

/// Computes the animated state of every guide into `r_state` (reused across frames: no
/// allocation after the first). Warnings (degenerate neighbourhoods, aliasing) are appended.
void prepare_guides_anim(const GuideRest& rest, const CurveSet& guides_anim, const Params& params,
                         GuideState& r_state, std::vector<std::string>* r_warnings = nullptr);

/// Same for any positions of the guides' points (used for the reconstructed neighbouring times
/// of the velocity pass, whose finite differences need the positions in double precision).
/// `orient` and `twist` may be empty.
void prepare_guides_state(const GuideRest& rest, std::span<const Vec3d> positions,
                          std::span<const Quatf> orient, std::span<const float> twist,
                          const Params& params, GuideState& r_state,
                          std::vector<std::string>* r_warnings = nullptr);

/// The frames part of prepare_guides_state alone: positions, tangents and rotations; the
/// extensions past the tips, their tables and the kernel's packed points are left as they
/// were. For the velocity pass, which reads only the rotations of its neighbouring states.
void prepare_guide_frames(const GuideRest& rest, std::span<const Vec3d> positions,
                          std::span<const Quatf> orient, std::span<const float> twist,
                          const Params& params, GuideState& r_state);

/// Fills GuideState::points4 from the positions and the rest parameters `u` (GuideRest's).
void pack_guide_state(std::span<const float> u, GuideState& state);

/// σ of guide `g`'s extension at arc length `e >= 0` past its tip.
inline float extension_sigma(const GuideState& state, const GuideExtension& ext, float e);

/// Position and unit tangent of guide `g`'s extension at arc length `e >= 0` past its tip.
/// Inline: it runs per curve point in the per-frame path.
inline float extension_sigma(const GuideState& state, const GuideExtension& ext, float e) {
  if (ext.table_size == 0) return e;
  const float x = e / ext.step;
  const int last = ext.table_size - 1;
  if (x < float(last)) {
    const int m = std::max(0, static_cast<int>(x));
    const float t = x - float(m);
    const Eigen::Vector2f& a = state.sigma_table[ext.table_offset + m];
    const Eigen::Vector2f& b = state.sigma_table[ext.table_offset + m + 1];
    const float t2 = t * t, t3 = t2 * t;
    // Cubic Hermite in e with the exact derivative dσ/de = 1 / |x'(σ)|.
    return (2 * t3 - 3 * t2 + 1) * a.x() + (t3 - 2 * t2 + t) * ext.step * a.y() +
           (-2 * t3 + 3 * t2) * b.x() + (t3 - t2) * ext.step * b.y();
  }
  // Past the table (no captured curve reads there): continue at the end's rate.
  const Eigen::Vector2f& b = state.sigma_table[ext.table_offset + last];
  return b.x() + (e - float(last) * ext.step) * b.y();
}

/// Position only of guide `g`'s extension at arc length `e >= 0` past its tip.
inline Vec3f extension_position(const GuideState& state, int g, float e) {
  const GuideExtension& ext = state.extensions[g];
  const float sigma = extension_sigma(state, ext, e);
  return ext.tip + ext.b * sigma + ext.c * (sigma * sigma);
}

inline void extension_point(const GuideState& state, int g, float e, Vec3f& r_position,
                            Vec3f& r_tangent) {
  const GuideExtension& ext = state.extensions[g];
  const float sigma = extension_sigma(state, ext, e);
  r_position = ext.tip + ext.b * sigma + ext.c * (sigma * sigma);
  const Vec3f d = ext.b + 2.0f * ext.c * sigma;
  const float norm = d.norm();
  r_tangent = norm > 0 ? Vec3f(d / norm) : Vec3f::UnitX();
}

/// One reading of a guide.
struct GuideSample {
  Vec3f position;
  Quatf rotation;
  Vec3f tangent;
  float twist;
  /// Whether the reading lies past the tip.
  bool extended;
  /// Before the tip: the point starting the segment read (an index into the state's arrays)
  /// and the fraction along it; at or past the tip: the tip and 0.
  int segment;
  float fraction;
};

/// Reads guide `g` of `state` at normalised rest parameter `u >= 0` (past 1: the extension).
GuideSample sample_guide(const GuideRest& rest, const GuideState& state, int g, float u);

}  // namespace hair
