/// \file
/// The built-in demo scene: a head-like skin, a dense groom of wavy and curly strands, guides
/// chosen from the groom, and an animation of the guides (head turn and nod, plus sway from a
/// small follow-the-leader hair simulation) with `v` and `accel` from the simulation's own
/// neighbouring frames. Deterministic for a given seed. Also used by the benchmarks.
#pragma once

#include <cstdint>
#include <vector>

#include "hair/curves.h"
#include "hair/mesh.h"

namespace hair::scene {

struct DemoSceneOptions {
  /// Dense curves on the scalp.
  int curves = 50000;
  /// Points per curve: uniformly in [min_points, max_points].
  int min_points = 24;
  int max_points = 32;
  /// Guides chosen from the groom.
  int guides = 300;
  /// Fraction of the guides cut shorter than the curves around them.
  float short_guide_fraction = 0.15f;
  /// Animated frames (numbered 1..frames) and their rate.
  int frames = 48;
  double fps = 24.0;
  std::uint32_t seed = 1;
};

struct DemoScene {
  CurveSet groom;
  CurveSet guides_rest;
  /// Per frame: the guides with point `v` and `accel` (units/s, units/s^2).
  std::vector<CurveSet> guides_anim;
  Mesh skin_rest;
  /// Per frame: skin point positions.
  std::vector<std::vector<Vec3f>> skin_anim;
  double fps = 24.0;
  /// Groom curve numbers the guides were chosen from (guide g <- groom curve guide_sources[g]).
  std::vector<int> guide_sources;
};

/// Builds the scene. Cost: O(curves * points) plus the guide simulation.
DemoScene make_demo_scene(const DemoSceneOptions& options);

}  // namespace hair::scene
