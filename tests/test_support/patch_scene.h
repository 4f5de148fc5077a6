// Small generated layouts for tests: guides and groom curves growing from a square patch.
#pragma once

#include <Eigen/Geometry>
#include <random>

#include "hair/curves.h"

namespace hair::test {

/// A wavy strand from `root` growing along +z, `n` points over `length`.
inline void wavy_strand(const Vec3f& root, float length, int n, float phase, float amplitude,
                        std::span<Vec3f> r_points) {
  for (int j = 0; j < n; ++j) {
    const float t = float(j) / float(n - 1);
    const float z = t * length;
    r_points[j] = root + Vec3f(amplitude * std::sin(6.0f * t + phase) * t,
                               amplitude * std::cos(5.0f * t + phase) * t - amplitude * t, z);
  }
}

/// Guides on a grid of `side` x `side` roots with spacing 1, each `guide_points` long.
inline CurveSet patch_guides(int side, int guide_points, float length, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> phase(0.0f, 6.28f);
  std::vector<int> counts(side * side, guide_points);
  CurveSet guides(counts);
  auto p = guides.positions_for_write();
  for (int i = 0; i < side * side; ++i) {
    const Vec3f root(float(i % side), float(i / side), 0.0f);
    wavy_strand(root, length, guide_points, phase(rng), 0.3f,
                p.subspan(i * guide_points, guide_points));
  }
  return guides;
}

/// Curves with random roots inside the patch, lengths in [0.6, 1.3] x `length`.
inline CurveSet patch_groom(int side, int curves, int points, float length, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> pos(0.0f, float(side - 1));
  std::uniform_real_distribution<float> phase(0.0f, 6.28f);
  std::uniform_real_distribution<float> scale(0.6f, 1.3f);
  std::vector<int> counts(curves, points);
  CurveSet groom(counts);
  auto p = groom.positions_for_write();
  for (int c = 0; c < curves; ++c) {
    const Vec3f root(pos(rng), pos(rng), 0.0f);
    wavy_strand(root, length * scale(rng), points, phase(rng), 0.3f, p.subspan(c * points, points));
  }
  return groom;
}

/// Returns `curves` with every point moved by x -> r x + t.
inline CurveSet transformed(const CurveSet& curves, const Eigen::Matrix3f& r, const Vec3f& t) {
  CurveSet out = curves;
  for (Vec3f& p : out.positions_for_write()) p = r * p + t;
  return out;
}

}  // namespace hair::test
