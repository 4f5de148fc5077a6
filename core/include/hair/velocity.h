/// \file
/// Velocity and acceleration transfer (SPEC §6). Per frame, once per guide: the guides are
/// reconstructed at t ± h from their `v` (and `accel`), their frames recomputed by the same code
/// as positions (§4), and per guide point the linear velocity and acceleration and the angular
/// velocity and acceleration of the frame are found. `deform_groom` then blends them with the
/// capture weights and transports each point rigidly about its blended guide.
#pragma once

#include <array>
#include <span>
#include <string>
#include <vector>

#include "hair/guides.h"

namespace hair {

/// How the neighbouring frames were reconstructed.
enum class VelocityMode {
  None,      ///< the guides have no `v`: no velocity is written
  Backward,  ///< `v` only: G(t - h) = G(t) - h v
  Centred,   ///< `v` and `accel`: G(t +- h) = G(t) +- h v + h^2/2 a
};

/// SPEC §6, `velocity_source = frames`: point `v` and `accel` at frame `f0 + at` (0, 1 or 2) of
/// three consecutive frames whose positions are `p0`, `p1`, `p2`, `h` seconds apart: the
/// derivatives there of the parabola through the three (centred at 1, one-sided at 0 and 2).
/// With `p2` empty (a two-frame shot) the line through `p0`, `p1`: `accel = 0`.
void motion_from_positions(std::span<const Vec3f> p0, std::span<const Vec3f> p1,
                           std::span<const Vec3f> p2, int at, double h, std::span<Vec3f> r_v,
                           std::span<Vec3f> r_accel);

/// Returns "none", "backward" or "centred" (the report's spelling).
const char* velocity_mode_name(VelocityMode mode);

/// Per guide point motion at the current frame (units/s, units/s^2, rad/s, rad/s^2).
struct GuideMotion {
  VelocityMode mode = VelocityMode::None;
  std::vector<Vec3f> velocity;
  std::vector<Vec3f> acceleration;
  std::vector<Vec3f> angular_velocity;
  std::vector<Vec3f> angular_acceleration;
  /// The same four vectors per point packed into three 4-wide vectors — (v, a.x), (a.yz, w.xy),
  /// (w.z, alpha) — so that the per-curve blend interpolates them with three vector operations.
  std::vector<std::array<Eigen::Vector4f, 3>> packed;
  /// Per guide, its tip's motion carried rigidly past the tip as a linear function of the
  /// offset d from the tip: packed(d) = [0..2] + d.x [3..5] + d.y [6..8] + d.z [9..11]
  /// (v + w x d, a + alpha x d + w x (w x d), w, alpha; SPEC §3).
  std::vector<std::array<Eigen::Vector4f, 12>> tip_linear;
};

/// Packs one point's motion (see GuideMotion::packed).
inline std::array<Eigen::Vector4f, 3> pack_motion(const Vec3f& v, const Vec3f& a, const Vec3f& w,
                                                  const Vec3f& alpha) {
  return {Eigen::Vector4f(v.x(), v.y(), v.z(), a.x()), Eigen::Vector4f(a.y(), a.z(), w.x(), w.y()),
          Eigen::Vector4f(w.z(), alpha.x(), alpha.y(), alpha.z())};
}

/// Unpacks one point's motion.
inline void unpack_motion(const std::array<Eigen::Vector4f, 3>& m, Vec3f& r_v, Vec3f& r_a,
                          Vec3f& r_w, Vec3f& r_alpha) {
  r_v = m[0].head<3>();
  r_a = Vec3f(m[0].w(), m[1].x(), m[1].y());
  r_w = Vec3f(m[1].z(), m[1].w(), m[2].x());
  r_alpha = m[2].tail<3>();
}

/// Reusable buffers for the reconstructed states.
struct MotionWorkspace {
  GuideState plus;
  GuideState minus;
  /// The guides' positions at t - h and (centred) t + h.
  std::vector<Vec3d> positions;
  std::vector<Vec3d> positions_plus;
  std::vector<Quatf> orient;
  std::vector<float> twist_rate;
  std::vector<std::uint8_t> aliased;
};

/// Computes the guides' motion for the frame whose state is `anim` (from `guides_anim`).
/// `r_motion.mode` tells what was possible. Warnings (aliasing) are appended.
void compute_guide_motion(const GuideRest& rest, const CurveSet& guides_anim,
                          const GuideState& anim, const Params& params, MotionWorkspace& workspace,
                          GuideMotion& r_motion, std::vector<std::string>* r_warnings = nullptr);

}  // namespace hair
