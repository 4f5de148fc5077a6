/// \file
/// USD ASCII layers (`.usda`) holding curves as `UsdGeomBasisCurves` (linear, non-periodic).
///
/// Writing: one prim `/hair/curves` under an Xform `/hair` (the default prim). `P` becomes
/// `points`, `v` `velocities`, `accel` `accelerations`, `width` (or twice `pscale`) `widths`,
/// `N` `normals`, `Cd` `primvars:displayColor`, `Alpha` `primvars:displayOpacity`, `uv`
/// `primvars:st`, every other attribute `primvars:<name>` (point and vertex attributes with
/// vertex interpolation, primitive uniform, detail constant). `extent` is computed from the
/// points and widths. A layer is either static (default values only) or a sequence: `points`,
/// `velocities`, `accelerations` and `extent` get a time sample per frame, other properties only
/// when they change. Anything that cannot be expressed (array attributes, groups, closed
/// polygons) is reported, never dropped silently.
///
/// Reading: every `BasisCurves` prim of the layer, concatenated, at a chosen time code (time
/// samples are interpolated linearly and held outside their range, as USD does), with the
/// inverse mapping. Cubic curves are read as their control points (with a warning); periodic
/// curves, transformed prims and other USD constructs outside plain geometry are errors.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "hair/io/geometry.h"

namespace hair::io {

/// Stage settings and the fallback width of a written layer.
struct UsdOptions {
  /// timeCodesPerSecond and framesPerSecond; time codes are frame numbers.
  double fps = 24.0;
  /// "Y" or "Z".
  std::string up_axis = "Y";
  double meters_per_unit = 1.0;
  /// Curve diameter (`widths`, constant) when the curves have neither `width` nor `pscale`;
  /// 0 means 0.1 mm expressed in scene units (1e-4 / meters_per_unit).
  double width = 0.0;
};

/// Encodes a static layer (no time samples).
std::string encode_usda(const Geometry& geometry, const UsdOptions& options,
                        const std::filesystem::path& path, Warnings* r_warnings = nullptr);
/// Writes a static layer atomically.
void write_usda(const std::filesystem::path& path, const Geometry& geometry,
                const UsdOptions& options, Warnings* r_warnings = nullptr);

/// Writes one layer holding a sequence of frames as time samples. Frames are added in
/// increasing time; each frame's values are streamed to temporary files beside the target, and
/// `finish()` assembles the layer and renames it into place. Without `finish()` (an error
/// part-way) nothing is left behind. The curve topology must not change between frames.
class UsdSequenceWriter {
 public:
  UsdSequenceWriter(std::filesystem::path path, UsdOptions options);
  ~UsdSequenceWriter();
  UsdSequenceWriter(const UsdSequenceWriter&) = delete;
  UsdSequenceWriter& operator=(const UsdSequenceWriter&) = delete;

  void add_frame(const Geometry& geometry, double time_code, Warnings* r_warnings = nullptr);
  /// Writes the layer; the writer cannot be used afterwards.
  void finish();
  const std::filesystem::path& path() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

/// A parsed `.usda` layer, from which geometry is taken at any time code.
class UsdLayer {
 public:
  /// Parses the file; throws IoError naming the file and line on a syntax error.
  explicit UsdLayer(const std::filesystem::path& path);
  /// Parses a layer already in memory (`path` names it in errors).
  UsdLayer(std::span<const std::uint8_t> bytes, const std::filesystem::path& path);
  ~UsdLayer();
  UsdLayer(UsdLayer&&) noexcept;
  UsdLayer& operator=(UsdLayer&&) noexcept;

  /// The curves at `time_code`; without one, default values, or the earliest sample of
  /// properties that have only time samples. Throws IoError naming the prim and property.
  Geometry geometry(std::optional<double> time_code = std::nullopt,
                    Warnings* r_warnings = nullptr) const;
  /// Every time code that some property of a curves prim has a sample at, ascending.
  std::vector<double> time_codes() const;
  /// Stage metadata (`timeCodesPerSecond`, `metersPerUnit`, ...) as authored; NaN if absent.
  double metadata_number(const std::string& key) const;

 private:
  struct Data;
  std::unique_ptr<Data> data_;
};

/// Reads a layer's curves (see UsdLayer::geometry).
Geometry read_usda(const std::filesystem::path& path,
                   std::optional<double> time_code = std::nullopt, Warnings* r_warnings = nullptr);

}  // namespace hair::io
