/// \file
/// Parameters of the deformer (SPEC §10) as one struct with defaults, plus a key/value view of
/// it so that apps can read JSON, `--set key=value` and print the defaults without the core
/// knowing any file format. Set once per run; read-only during capture and deform.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace hair {

enum class RadiusMode { Computed, Explicit };
enum class DeformMode { Translate, SwingPinned, SwingSlide };
enum class Extrapolation { Linear, Polynomial };
enum class TwistExtension { Extrapolate, Hold, Normalize };
enum class UncapturedMode { Separate, Delete, Skin };
enum class DebugMode { None, GuideSelection, ExtrapolatedGuides };
enum class WeightKernel { Shepard, Gaussian, Uniform };
/// Where the guides' `v` / `accel` come from (SPEC §6).
enum class VelocitySource { Attribute, Frames, None };

struct Params {
  /// How the capture search radius is found: from the local guide spacing or `radius`.
  RadiusMode radius_mode = RadiusMode::Computed;
  /// Explicit search radius in scene units (> 0); used when radius_mode is Explicit.
  double radius = 1.0;
  /// Scale on the search radius in the strictest capture pass (> 0).
  double radius_scale = 1.5;
  /// Scale on the search radius in the most permissive pass (> 0).
  double radius_scale_relaxed = 3.0;
  /// Guide roots averaged for the computed radius: mean of the 2nd..(n+1)-th nearest (>= 1).
  int spacing_neighbors = 3;
  /// Largest root-to-tip direction angle between curve and guide, strict pass, radians [0, pi].
  double max_angle = 0.5;
  /// Largest direction angle in the most permissive pass, radians [0, pi].
  double max_angle_relaxed = 1.5708;
  /// A guide must be at least this times the curve's length, strict pass (>= 0).
  double min_length_ratio = 0.5;
  /// Minimum length ratio in the most permissive pass (>= 0).
  double min_length_ratio_relaxed = 0.0;
  /// Whether guides longer than max_length_ratio times the curve are rejected.
  bool use_max_length_ratio = false;
  /// Longest guide allowed relative to the curve, strict pass (> 0).
  double max_length_ratio = 3.0;
  /// Longest guide allowed in the most permissive pass (> 0).
  double max_length_ratio_relaxed = 6.0;
  /// Most guides blended per curve, nearest first (>= 1).
  int max_guides = 4;
  /// Capture passes from strict to permissive (>= 1).
  int iterations = 3;
  /// Displacement mode (SPEC §5).
  DeformMode mode = DeformMode::SwingSlide;
  /// Translate mode only: restore every rest segment length after moving.
  bool preserve_length = true;
  /// How guides are extended past their tips.
  Extrapolation extrapolation = Extrapolation::Polynomial;
  /// Whether the `twist` parameter rotates curves about the blended guide (swing modes).
  bool use_twist = false;
  /// Twist at the guide tip in radians (finite).
  double twist = 0.0;
  /// How the twist continues past the blended guide's length.
  TwistExtension twist_extension = TwistExtension::Extrapolate;
  /// Pull of curves that drifted away from their guide back to the rest distance, [0, 1].
  double tightening = 0.0;
  /// Frames per second of the guide animation; the unit of `v` and `accel` (> 0).
  double fps = 24.0;
  /// What happens to curves no guide captured.
  UncapturedMode uncaptured = UncapturedMode::Separate;
  /// Debug geometry written to the debug output.
  DebugMode debug = DebugMode::None;
  /// Curves (their prim `id`, else primitive number) shown by the debug output.
  std::vector<std::int64_t> debug_ids;
  /// Guides per guide (itself included) whose roots define its animated root frame (>= 3).
  int frame_neighbors = 6;
  /// Kernel turning root distances into blend weights.
  WeightKernel weight_kernel = WeightKernel::Shepard;
  /// `attribute`: the guides' own `v` / `accel`; `frames`: differences of the neighbouring
  /// frames' guide positions (the command line reads them); `none`: no velocity.
  VelocitySource velocity_source = VelocitySource::Attribute;
};

/// A parameter value as it appears in JSON or on the command line.
using ParamValue = std::variant<bool, std::int64_t, double, std::string, std::vector<std::int64_t>>;

/// The kind of value a key takes.
enum class ParamKind { Bool, Int, Real, Choice, IntList };

struct ParamEntry {
  std::string_view key;
  ParamKind kind;
  ParamValue value;
  /// For Choice keys: the allowed names.
  std::vector<std::string_view> choices;
};

/// Returns every parameter of `params` in SPEC order.
std::vector<ParamEntry> param_entries(const Params& params);

/// Sets the parameter `key` from `value`; an Int value is accepted for a Real key. Returns an
/// empty string on success, else a message naming the key and the problem (unknown key, wrong
/// type, unknown choice). Ranges are checked by validate().
std::string set_param(Params& params, std::string_view key, const ParamValue& value);

/// Returns an empty string when every parameter is in range, else a message naming the first
/// key that is not and its allowed range.
std::string validate(const Params& params);

/// Returns warnings about legal but suspicious settings (a relaxed criterion stricter than its
/// strict value).
std::vector<std::string> param_warnings(const Params& params);

}  // namespace hair
