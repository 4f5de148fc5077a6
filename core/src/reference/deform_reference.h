// The reference deformer: SPEC §3–§6 written plainly, one function per step and in double
// precision, as the oracle the fast paths (the SIMD blend kernels and everything around them)
// are tested against. It shares no code with them beyond the data model: it finds its own frame
// neighbours, frames, extensions and segments. Obviously correct beats fast here (a curve costs
// a few microseconds per point and guide); read it beside docs/SPEC.md.
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <optional>
#include <span>
#include <vector>

#include "hair/capture.h"
#include "hair/curves.h"
#include "hair/params.h"
#include "hair/velocity.h"

namespace hair::reference {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

// ---- SPEC §4: guide frames ----------------------------------------------------------------

/// Unit tangents per point: `p[j+1] - p[j-1]`, one-sided at the ends; a point within 1e-9 L of
/// the point before it takes that point's tangent.
std::vector<Vec3> point_tangents(std::span<const Vec3> p, double length);

/// The rest root frame: tangent `t`, normal `t x a` (normalised) for the world axis `a` least
/// aligned with `t`, binormal `t x n`.
Mat3 rest_root_frame(const Vec3& t);

/// Rotation-minimising frames by double reflection, from `root` (columns T, N, B) at point 0.
/// A point within 1e-9 L of the point before it takes that point's frame.
std::vector<Mat3> rotation_minimising_frames(std::span<const Vec3> p, std::span<const Vec3> t,
                                             const Mat3& root, double length);

/// Each guide's `count` nearest non-degenerate guide roots at rest, itself included, equal
/// distances by guide index (empty for degenerate guides).
std::vector<std::vector<int>> frame_neighbours(const CurveSet& guides_rest,
                                               std::span<const std::uint8_t> degenerate, int count);

/// The proper rotation M maximising tr(M^T S) for S = Σ (r'_k - c')(r_k - c)^T + λ Σ T'_k T_k^T
/// over the neighbours k, λ = 0.01 l² with `spacing` l. Empty when the second singular value of
/// S is below 1e-6 of the first (M is then the identity, with a warning).
std::optional<Mat3> neighbourhood_rotation(std::span<const Vec3> roots_rest,
                                           std::span<const Vec3> roots_anim,
                                           std::span<const Vec3> tangents_rest,
                                           std::span<const Vec3> tangents_anim, double spacing);

/// The animated root frame: `m * rest_root`, then turned by the smallest rotation that takes
/// its tangent onto `anim_tangent` (antiparallel: a half turn about its normal).
Mat3 anim_root_frame(const Mat3& m, const Mat3& rest_root, const Vec3& anim_tangent);

// ---- SPEC §3: a guide in one state, read at u ------------------------------------------------

/// The continuation of a guide past its tip: x(σ) = tip + bσ + cσ² (c = 0: linear, |b| = 1).
struct Extension {
  Vec3 tip = Vec3::Zero();
  Vec3 b = Vec3::Zero();
  Vec3 c = Vec3::Zero();
};

/// Fits the extension of one state's guide: linear along the last segment, or the least-squares
/// parabola through the tip fitted to the last min(4, n) points (σ the state's arc length from
/// the tip, negative along the guide); fewer than 3 points or a degenerate fit: linear.
Extension fit_extension(std::span<const Vec3> p, std::span<const double> arc, double length,
                        Extrapolation mode);

/// The point at arc length `e >= 0` along the extension, and its unit tangent.
Vec3 extension_point(const Extension& x, double e);
Vec3 extension_tangent(const Extension& x, double e);

/// One guide in one state: what reading it at u needs.
struct GuideFrames {
  std::vector<Vec3> points;
  std::vector<double> arc;
  double length = 0.0;
  std::vector<Vec3> tangents;
  std::vector<Mat3> frames;
  /// Per point the rotation rest -> this state (the identity at rest).
  std::vector<Quat> rotations;
  /// Per point `twist` of this state minus rest (zeros when the guides have none).
  std::vector<double> twist;
  Extension extension;
};

/// Per guide point motion (SPEC §6): velocity, acceleration, angular velocity, angular
/// acceleration.
struct PointMotion {
  Vec3 v = Vec3::Zero();
  Vec3 a = Vec3::Zero();
  Vec3 w = Vec3::Zero();
  Vec3 alpha = Vec3::Zero();
};

/// A guide read at one u.
struct GuideReading {
  Vec3 position = Vec3::Zero();
  Quat rotation = Quat::Identity();
  Vec3 tangent = Vec3::UnitX();
  PointMotion motion;
  bool past_tip = false;
};

/// Reads `state` at `u = s / L_rest` (`rest_u`: each point's rest arc length over the rest
/// length): between points linearly (rotations by normalised lerp), past the tip on the extension
/// with the tip's rotation and its motion carried rigidly. `motion` may be empty.
GuideReading read_guide(std::span<const double> rest_u, const GuideFrames& state,
                        std::span<const PointMotion> motion, double u);

/// The motion of a guide's tip carried rigidly to the point `d` from it (past the tip, SPEC §3):
/// v + w x d, a + alpha x d + w x (w x d), w, alpha.
PointMotion carry_rigidly(const PointMotion& tip, const Vec3& d);

/// A guide's twist attribute read for a curve point at rest arc length `s` (SPEC §5), where
/// `twist_at(u)` reads the guide's twist at `u` in [0, 1] (its tip's at 1): extrapolate `tw(1) u`
/// past the tip, hold `tw(1)`, normalize: at `s / max(L_c, L_g)`.
template <class TwistAt>
double guide_twist(const TwistAt& twist_at, double guide_length, double curve_length, double s,
                   TwistExtension mode) {
  if (mode == TwistExtension::Normalize) return twist_at(s / std::max(curve_length, guide_length));
  const double u = s / guide_length;
  if (u <= 1.0) return twist_at(u);
  return mode == TwistExtension::Extrapolate ? twist_at(1.0) * u : twist_at(1.0);
}

// ---- SPEC §3: the blended guide of a curve ---------------------------------------------------

struct BlendedGuide {
  Vec3 rest = Vec3::Zero();
  Vec3 anim = Vec3::Zero();
  Quat rotation = Quat::Identity();
  Vec3 tangent = Vec3::UnitX();
  double twist = 0.0;
  PointMotion motion;
};

/// The blended guide at one curve point from its guides' readings in this state and their twist
/// values (guide_twist), with the capture's weights: positions, tangents (then normalised), twist
/// and motion summed with the weights; rotations too, each first signed towards that of guide
/// `lead` (the highest weight), then normalised. `rest` (B_rest) is left to the caller.
BlendedGuide blend_readings(std::span<const double> weights, std::span<const GuideReading> now,
                            std::span<const double> twists, std::size_t lead);

// ---- SPEC §5: displacement ---------------------------------------------------------------

/// The twist angle of the parameter at rest arc length `s` (`twist * f(s)`).
double parameter_twist(const Params& params, double s, double blended_length, double curve_length);

/// Rotates `v` right-handedly about the unit `axis` by `angle`.
Vec3 rotate_about(const Vec3& v, const Vec3& axis, double angle);

/// One point displaced in `mode` (§5): translate `p + B_anim - B_rest`, swing
/// `B_anim + Tw R (p - B_rest)`.
Vec3 displace(DeformMode mode, const Vec3& p, const BlendedGuide& b);

/// §5.1: the curve translated so that its root lands on `target`.
void attach_root(std::span<Vec3> points, const Vec3& target);

/// One step of §5.2: point j placed at rest segment length `l` from the placed point j - 1,
/// towards `before` (point j before preservation); a zero direction falls back to the segment
/// before preservation (`before_previous` to `before`), then to the unit `blended_tangent`.
/// `r_stretch` gets a_j = l / |d| for the direction d used (0 when every one is zero).
Vec3 preserve_step(const Vec3& placed_previous, const Vec3& before_previous, const Vec3& before,
                   double l, const Vec3& blended_tangent, double* r_stretch = nullptr);

/// §5.2: follow-the-leader from the root of `before` (the points before preservation) into
/// `r_points`, each segment to its rest length `arc[j] - arc[j - 1]` (preserve_step). When
/// `r_condition` is not empty it gets per point the condition of the chain: how much an error ε
/// in the points before preservation can grow to at that point (κ_0 = 1, κ_j = max(1, |1 -
/// a_j|) κ_{j-1} + a_j). Where the curve is compressed (d_j much shorter than l_j) a step
/// amplifies what came before: tests bound a fast path's error by ε κ_j.
void preserve_length(std::span<const Vec3> before, std::span<const double> arc,
                     std::span<const BlendedGuide> blended, std::span<Vec3> r_points,
                     std::span<double> r_condition = {});

/// §5.3: pulls each point towards `B_anim` where it drifted farther from it than its rest point
/// lies from `B_rest`. Returns the largest move.
double tighten(std::span<Vec3> points, std::span<const BlendedGuide> blended,
               std::span<const Vec3> rest_points, double amount);

/// §6: the blended guide's motion carried rigidly to a deformed point `p` (translate: v_B).
void transport_motion(DeformMode mode, const BlendedGuide& b, const Vec3& p, Vec3* r_velocity,
                      Vec3* r_acceleration);

/// Where deform_curve writes one curve: its points (and `before`, the points before length
/// preservation, as scratch), and when not empty its velocities, accelerations and the
/// condition of its length preservation.
struct CurveOutput {
  std::span<Vec3> positions;
  std::span<Vec3> before;
  std::span<Vec3> velocity = {};
  std::span<Vec3> acceleration = {};
  std::span<double> length_condition = {};
};

/// §5 and §6 for one curve of rest points `rest` (rest arc lengths `arc`) from its blended
/// guide at every point: displacement in the mode, root attachment (`root_target`, or none),
/// length preservation (swing_slide; translate with preserve_length), tightening, and the
/// motion transport. Returns the largest move of tightening.
double deform_curve(const Params& params, std::span<const Vec3> rest, std::span<const double> arc,
                    std::span<const BlendedGuide> blended, const Vec3* root_target,
                    const CurveOutput& out);

// ---- SPEC §6: guide motion ----------------------------------------------------------------

/// Per guide point motion from the guides' `v` (and `accel`) by reconstructing the neighbouring
/// states; `mode` tells which reconstruction ran.
struct GuideMotionResult {
  VelocityMode mode = VelocityMode::None;
  std::vector<std::vector<PointMotion>> guides;
};

// ---- The whole deformer ------------------------------------------------------------------

struct Result {
  std::vector<Vec3> positions;
  /// Empty unless the guides carry `v` (accelerations: `accel`).
  std::vector<Vec3> velocity;
  std::vector<Vec3> acceleration;
  VelocityMode velocity_mode = VelocityMode::None;
  /// Per point: rest arc length, blended guide at rest and animated (for tests of §3 alone).
  std::vector<BlendedGuide> blended;
  /// Per point the condition of length preservation (1 where it does not run).
  std::vector<double> length_condition;
};

/// Deforms every captured curve of `groom_rest` (SPEC §3–§6) with the guides and weights of
/// `capture`; uncaptured curves stay at rest (v = 0). `root_targets` (per curve, or empty):
/// the animated attachment points of §5.1.
Result deform(const CurveSet& groom_rest, const CurveSet& guides_rest, const CurveSet& guides_anim,
              const Capture& capture, const Params& params,
              std::span<const Vec3f> root_targets = {});

}  // namespace hair::reference
