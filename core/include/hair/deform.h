/// \file
/// Displacement (SPEC §3, §5): every captured curve follows its blended guide — `translate`,
/// `swing_pinned` or `swing_slide` — then root attachment, follow-the-leader length
/// preservation and guide tightening. `bind_groom` runs once (per point rest arc length and
/// offset from the blended rest guide); `deform_groom` runs per frame, parallel over curves,
/// allocation-free after the first frame and bit-identical for any thread count.
#pragma once

#include <cstdint>

#include <memory>
#include <span>
#include <string_view>
#include <vector>

#include "hair/capture.h"
#include "hair/guides.h"
#include "hair/velocity.h"

namespace hair {

/// The groom bound to the rest guides through its capture, computed once (bind_groom): per
/// curve its rest length L_c and blended guide length L_B = sum w_i L_i, per point its rest arc
/// length from the root and its offset from the blended rest guide at that arc length (for an
/// uncaptured curve, its rest position). How deform_groom lays these out for its per-frame loop
/// is private to hair::core (Binding::Layout, core/src/binding_layout.h).
class Binding {
 public:
  struct Layout;

  Binding();
  explicit Binding(Layout layout);
  Binding(const Binding& other);
  Binding& operator=(const Binding& other);
  Binding(Binding&& other) noexcept;
  Binding& operator=(Binding&& other) noexcept;
  ~Binding();

  int curves_num() const;
  float curve_length(int c) const;
  float blended_length(int c) const;
  /// Curve c's points, root first.
  std::span<const float> arc_lengths(int c) const;
  std::span<const Vec3f> offsets(int c) const;
  /// Points of the longest curve.
  int longest_curve() const;

  const Layout& layout() const { return *layout_; }
  Layout& layout() { return *layout_; }

 private:
  std::unique_ptr<Layout> layout_;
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
