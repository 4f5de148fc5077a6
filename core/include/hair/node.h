/// \file
/// The guide-deform node as a whole (SPEC §1, §7, §8): `setup_node` runs once (capture, guide
/// rest data, binding, skin binding, output layout); `cook_frame` runs per frame and fills the
/// three outputs — deformed curves, uncaptured curves at rest, debug geometry. Apps and the
/// viewer drive this; it reads and writes no files.
#pragma once

#include <optional>
#include <span>
#include <string>
#include <vector>

#include "hair/capture.h"
#include "hair/deform.h"
#include "hair/guides.h"
#include "hair/large_pages.h"
#include "hair/mesh.h"
#include "hair/params.h"
#include "hair/skin.h"
#include "hair/velocity.h"

namespace hair {

/// Everything computed once.
struct NodeSetup {
  Params params;
  Capture capture;
  CaptureStats capture_stats;
  GuideRest guides;
  Binding binding;
  /// Root attachment (empty when no skin was given).
  SkinBinding skin;
  /// Groom curves in output 1, in groom order.
  std::vector<int> output_curves;
  /// Groom curves no guide captured (output 2 lists them all, at rest, unless deleted).
  std::vector<int> uncaptured_curves;
  /// Uncaptured curves moved rigidly with the skin (uncaptured = skin).
  std::vector<int> skin_curves;
  /// Output 1 at rest with every output attribute (`id`, `guides`, `weights`,
  /// `capture_iteration`, skin binding); per frame only positions change.
  CurveSet deformed_template;
  /// Output 2 (at rest, never changes).
  CurveSet uncaptured_output;
  /// Groom curve numbers selected for debug output.
  std::vector<int> debug_curves;
  /// Per groom curve: its `id` (the prim attribute, else the curve number).
  std::vector<std::int64_t> curve_ids;
  std::vector<std::string> warnings;
};

/// Prepares the node. `skin_rest` may be null. Throws InputError naming the element for bad
/// input (existing capture attributes, skin binding, unknown debug ids, `uncaptured = skin`
/// without a skin). Params must be valid (see validate()).
NodeSetup setup_node(const CurveSet& groom_rest, const CurveSet& guides_rest, const Mesh* skin_rest,
                     const Params& params);

/// Buffers reused from frame to frame.
struct FrameWorkspace {
  /// Skip the velocity pass even when the guides carry `v` (interactive viewing).
  bool skip_velocity = false;
  GuideState state;
  /// The deformed points, v and accel of every groom curve, on large pages (large_pages.h).
  LargeVector<Vec3f> positions;
  std::vector<Vec3f> root_targets;
  MotionWorkspace motion_workspace;
  GuideMotion motion;
  LargeVector<Vec3f> velocity;
  LargeVector<Vec3f> acceleration;
  /// The velocity reconstruction of the first frame cooked with this workspace: every later
  /// frame must use the same (a sequence whose guides gain or lose `v`/`accel` is an error).
  std::optional<VelocityMode> sequence_velocity;
};

struct FrameStats {
  /// Seconds for guide preparation and deformation (velocity blending included).
  double deform_s = 0.0;
  /// Seconds for reconstructing the neighbouring guide states and their motion.
  double velocity_s = 0.0;
  double max_segment_error = 0.0;
  double max_tightening_move = 0.0;
};

struct FrameResult {
  /// Output 1: deformed curves.
  CurveSet deformed;
  /// Output 2: the uncaptured curves at rest (SPEC §7), with `v = 0` when the frame writes
  /// velocity (SPEC §6); refreshed only when that changes.
  CurveSet uncaptured;
  /// Output 3: debug geometry (empty unless params.debug is set).
  CurveSet debug;
  /// What the velocity pass did; with anything but None, `deformed` carries point `v` (and
  /// `accel` when Centred).
  VelocityMode velocity = VelocityMode::None;
  FrameStats stats;
  std::vector<std::string> warnings;
};

/// Cooks one frame: `guides_anim` must match the rest guides (checked: InputError), and
/// `skin_anim` holds the animated skin points when the setup has a skin (else empty);
/// `skin_velocity`, when the skin carries `v`, its point velocities (for curves moved with it).
/// The first frame cooked with `workspace` fixes the sequence's velocity reconstruction: when
/// it is None a warning says so (once); a later frame with another is an InputError.
void cook_frame(const NodeSetup& setup, const CurveSet& groom_rest, const CurveSet& guides_rest,
                const CurveSet& guides_anim, const Mesh* skin_rest,
                std::span<const Vec3f> skin_anim, FrameWorkspace& workspace, FrameResult& r_result,
                std::span<const Vec3f> skin_velocity = {});

/// The deformed points of the whole groom, in groom order, of the last frame `cook_frame` cooked
/// with `workspace` into `result`: output 1's own points when it holds every curve (they are
/// deformed straight into it), else the workspace's.
std::span<const Vec3f> deformed_groom_points(const NodeSetup& setup,
                                             const FrameWorkspace& workspace,
                                             const FrameResult& result);

/// Where `cook_frame_points` writes a frame: the deformed points of the whole groom in groom
/// order (uncaptured curves at rest), and, when the frame has motion, their `v` and `accel`.
/// Each span has the groom's size; an empty `velocity` / `acceleration` means the workspace's own.
struct FramePoints {
  std::span<Vec3f> positions;
  std::span<Vec3f> velocity;
  std::span<Vec3f> acceleration;
};

/// The per-point part of `cook_frame`, into the caller's buffers: guide preparation, velocity
/// reconstruction, deformation and the skin's curves. Fills `r_result`'s warnings, velocity and
/// stats, and leaves its outputs untouched (a DCC writing into its own arrays builds none).
void cook_frame_points(const NodeSetup& setup, const CurveSet& groom_rest,
                       const CurveSet& guides_rest, const CurveSet& guides_anim,
                       const Mesh* skin_rest, std::span<const Vec3f> skin_anim,
                       FrameWorkspace& workspace, const FramePoints& to, FrameResult& r_result,
                       std::span<const Vec3f> skin_velocity = {});

/// Builds the debug geometry of SPEC §8 for the selected curves from a cooked frame.
/// `deformed` holds the deformed positions of the whole groom.
CurveSet build_debug_geometry(const NodeSetup& setup, const CurveSet& groom_rest,
                              const CurveSet& guides_rest, const CurveSet& guides_anim,
                              const GuideState& anim, std::span<const Vec3f> deformed);
/// Same for any `mode` and groom curve numbers `curves` (the viewer's live selection).
CurveSet build_debug_geometry(const NodeSetup& setup, DebugMode mode, std::span<const int> curves,
                              const CurveSet& groom_rest, const CurveSet& guides_rest,
                              const CurveSet& guides_anim, const GuideState& anim,
                              std::span<const Vec3f> deformed);

}  // namespace hair
