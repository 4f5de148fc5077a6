/// \file
/// `Geometry`: the exchange form of every file format — a Houdini-style detail with points,
/// vertices (each naming a point), polygon primitives (open polylines or closed polygons, each a
/// run of consecutive vertices) and attributes on all four domains, plus named groups. Readers
/// produce it and writers take it, so `convert` never loses what both formats can hold. The
/// deformer works on `CurveSet` and `Mesh`; `to_curves` / `to_mesh` convert with clear errors.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "hair/curves.h"
#include "hair/io/error.h"
#include "hair/mesh.h"

namespace hair::io {

/// A named element group (Houdini point / primitive / vertex group).
struct Group {
  AttrDomain domain = AttrDomain::Point;
  std::string name;
  /// One flag per element of the domain.
  std::vector<std::uint8_t> members;
};

struct Geometry {
  /// Per vertex, the point it sits on.
  std::vector<int> vertex_points;
  /// Primitive i owns vertices [prim_offsets[i], prim_offsets[i+1]).
  std::vector<int> prim_offsets{0};
  /// Per primitive: 1 for a closed polygon, 0 for an open polyline.
  std::vector<std::uint8_t> prim_closed;

  /// Point attributes; "P" (3 floats, qualifier "point") holds the positions.
  AttributeSet points;
  AttributeSet vertices;
  AttributeSet prims;
  AttributeSet detail{1};
  std::vector<Group> groups;

  std::int64_t points_num() const { return points.size(); }
  std::int64_t vertices_num() const { return static_cast<std::int64_t>(vertex_points.size()); }
  int prims_num() const { return static_cast<int>(prim_offsets.size()) - 1; }

  const AttributeSet& attributes(AttrDomain domain) const;
  AttributeSet& attributes(AttrDomain domain);
  /// Whether vertex i sits on point i for every vertex (every curve owns its points).
  bool has_identity_topology() const;
};

/// Returns "P" as float positions; throws IoError naming `path` when it is missing or not a
/// numeric attribute of size 3 or 4 (the 4th component is ignored).
std::vector<Vec3f> positions_of(const Geometry& geometry, const std::filesystem::path& path);

/// Converts open polyline primitives to curves. Vertex attributes become point attributes
/// (points shared by several vertices are duplicated, with a warning). Throws IoError naming
/// `path` and the primitive when the geometry holds closed polygons.
CurveSet to_curves(const Geometry& geometry, const std::filesystem::path& path,
                   Warnings* r_warnings = nullptr);
/// Converts closed polygons to a mesh. Throws IoError naming `path` and the primitive when a
/// primitive is an open curve or has fewer than 3 vertices.
Mesh to_mesh(const Geometry& geometry, const std::filesystem::path& path);

/// Curves as open polylines, each vertex on its own point.
Geometry from_curves(const CurveSet& curves);
/// A mesh as closed polygons.
Geometry from_mesh(const Mesh& mesh);

/// Checks internal consistency (sizes, index ranges); throws IoError naming `path`.
void validate_geometry(const Geometry& geometry, const std::filesystem::path& path);

}  // namespace hair::io
