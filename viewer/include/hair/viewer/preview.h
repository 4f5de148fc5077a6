/// \file
/// Offscreen preview renders of deformed curves for compositing: colour, camera depth and
/// screen-space motion vectors from the curves' velocity (and acceleration), rendered with VTK
/// (the motion vectors through vtkValuePass, as exact float values per pixel).
#pragma once

#include <memory>
#include <optional>
#include <span>

#include "hair/curves.h"

namespace hair::viewer {

struct PreviewCamera {
  Vec3f eye = Vec3f::Zero();
  Vec3f target = Vec3f::Zero();
  Vec3f up = Vec3f::UnitY();
  /// Vertical field of view, degrees.
  float fov = 30.0f;
};

/// One rendered frame; every buffer has width * height entries (2 per pixel for vectors),
/// top row first.
struct PreviewImage {
  int width = 0;
  int height = 0;
  std::vector<float> rgba;  // 4 per pixel, premultiplied by alpha (0 where there is no curve)
  /// Distance from the camera plane along the view axis; +inf where there is no curve.
  std::vector<float> depth;
  /// Where the curve under each pixel is one frame later / was one frame earlier, in pixels:
  /// u to the right, v up (Nuke's convention); 0 where there is no curve.
  std::vector<float> forward;
  std::vector<float> backward;
  /// World to camera (camera looks down -z) and world to NDC ([-1, 1]^2, y up), column vectors.
  Eigen::Matrix4d world_to_camera = Eigen::Matrix4d::Identity();
  Eigen::Matrix4d world_to_ndc = Eigen::Matrix4d::Identity();
  PreviewCamera camera;
};

class PreviewRenderer {
 public:
  /// `camera` empty: framed on the first rendered curves (looking along -z, y up) and then
  /// kept for every frame. Throws std::runtime_error when there is no X display (Debian's VTK
  /// renders through X; run under xvfb-run on machines without one).
  PreviewRenderer(int width, int height, std::optional<PreviewCamera> camera);
  ~PreviewRenderer();
  PreviewRenderer(const PreviewRenderer&) = delete;
  PreviewRenderer& operator=(const PreviewRenderer&) = delete;

  /// Renders `curves`; `velocity` / `acceleration` (per point, units per second, may be empty)
  /// give the motion vectors, over one frame of 1 / fps seconds.
  PreviewImage render(const CurveSet& curves, std::span<const Vec3f> velocity,
                      std::span<const Vec3f> acceleration, double fps);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hair::viewer
