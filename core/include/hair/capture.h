/// \file
/// Capture (SPEC §2): which guides drive each groom curve, and with which weights. Runs once at
/// rest, O(curves * log(guides)), parallel over curves; the result is an immutable table that
/// every frame reads. Criteria: root distance within the search radius, root-to-tip direction
/// angle, length ratios; nearest first up to `max_guides`, in passes from strict to relaxed.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "hair/curves.h"
#include "hair/params.h"

namespace hair {

/// Why a curve has no guides.
enum class Uncaptured : std::uint8_t { No, Degenerate, NoCandidate };

/// Root, tip, length and direction of one curve (SPEC §2), in double precision.
struct CurveFeature {
  Vec3d root = Vec3d::Zero();
  Vec3d tip = Vec3d::Zero();
  /// Unit root-to-tip direction (zero when degenerate).
  Vec3d direction = Vec3d::Zero();
  /// Polyline length.
  double length = 0.0;
  /// Fewer than 2 points, a non-finite coordinate, zero length or root == tip.
  bool degenerate = true;
};

/// Returns the features of every curve (`curves.curves_num()` entries).
std::vector<CurveFeature> compute_curve_features(const CurveSet& curves);

struct CaptureStats {
  int curves = 0;
  int captured = 0;
  int degenerate = 0;
  int no_candidate = 0;
  /// Curves captured in each pass.
  std::vector<int> per_iteration;
  /// Entry k: captured curves with k guides (index 0 unused).
  std::vector<int> guides_per_curve;
  /// Whether `guides`/`weights` came from the groom's attributes.
  bool from_attributes = false;
  std::vector<std::string> warnings;
};

/// The capture table: per curve its guides (highest weight first, ties by guide index) and
/// weights summing to 1; per guide its frame neighbours (SPEC §4) and the largest normalised
/// parameter any curve reads on it.
struct Capture {
  std::vector<int> offsets{0};
  std::vector<int> guide_ids;
  std::vector<float> weights;
  /// Capture pass per curve, -1 when uncaptured.
  std::vector<int> iteration;
  std::vector<Uncaptured> uncaptured;
  /// Per guide: frame neighbours [frame_neighbor_offsets[g], frame_neighbor_offsets[g+1]).
  std::vector<int> frame_neighbor_offsets{0};
  std::vector<int> frame_neighbors;
  /// Per guide: whether it is degenerate (takes no part in anything).
  std::vector<std::uint8_t> guide_degenerate;
  /// Per guide: max over the curves it drives of L_curve / L_guide (>= 1).
  std::vector<float> guide_max_u;

  int curves_num() const { return static_cast<int>(offsets.size()) - 1; }
  int guides_num() const { return static_cast<int>(guide_degenerate.size()); }
  bool is_captured(int curve_i) const { return offsets[curve_i + 1] > offsets[curve_i]; }
  std::span<const int> guides_of(int curve_i) const {
    return std::span<const int>(guide_ids).subspan(offsets[curve_i],
                                                   offsets[curve_i + 1] - offsets[curve_i]);
  }
  std::span<const float> weights_of(int curve_i) const {
    return std::span<const float>(weights).subspan(offsets[curve_i],
                                                   offsets[curve_i + 1] - offsets[curve_i]);
  }
  std::span<const int> frame_neighbors_of(int guide_i) const {
    return std::span<const int>(frame_neighbors)
        .subspan(frame_neighbor_offsets[guide_i],
                 frame_neighbor_offsets[guide_i + 1] - frame_neighbor_offsets[guide_i]);
  }
};

/// Captures `groom` (rest) to `guides_rest`. Uses the groom's prim `guides`/`weights` arrays
/// when it has both (validated: throws InputError naming the curve); otherwise runs the passes.
Capture capture_guides(const CurveSet& groom, const CurveSet& guides_rest, const Params& params,
                       CaptureStats* r_stats = nullptr);

/// Writes prim `guides` (int array), `weights` (float array) and `capture_iteration` (int).
void write_capture_attributes(const Capture& capture, CurveSet& r_groom);

}  // namespace hair
