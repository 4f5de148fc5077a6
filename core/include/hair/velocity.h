/// \file
/// Velocity and acceleration transfer (SPEC §6). Per frame, once per guide: the guides are
/// reconstructed at t ± h from their `v` (and `accel`), their frames recomputed by the same code
/// as positions (§4), and per guide point the linear velocity and acceleration and the angular
/// velocity and acceleration of the frame are found. `deform_groom` then blends them with the
/// capture weights and transports each point rigidly about its blended guide.
#pragma once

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

/// Returns "none", "backward" or "centred" (the report's spelling).
const char* velocity_mode_name(VelocityMode mode);

/// Per guide point motion at the current frame (units/s, units/s^2, rad/s, rad/s^2).
struct GuideMotion {
  VelocityMode mode = VelocityMode::None;
  std::vector<Vec3f> velocity;
  std::vector<Vec3f> acceleration;
  std::vector<Vec3f> angular_velocity;
  std::vector<Vec3f> angular_acceleration;
};

/// Reusable buffers for the reconstructed states.
struct MotionWorkspace {
  GuideState plus;
  GuideState minus;
  std::vector<Vec3d> positions;
};

/// Computes the guides' motion for the frame whose state is `anim` (from `guides_anim`).
/// `r_motion.mode` tells what was possible. Warnings (aliasing) are appended.
void compute_guide_motion(const GuideRest& rest, const CurveSet& guides_anim,
                          const GuideState& anim, const Params& params, MotionWorkspace& workspace,
                          GuideMotion& r_motion, std::vector<std::string>* r_warnings = nullptr);

}  // namespace hair
