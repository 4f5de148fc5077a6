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

/// One property of the objects an indexpair attribute indexes (for `boneCapture`: `pCaptPath`,
/// the bone names, and `pCaptData`, 20 floats per bone): `values` has one tuple per object, its
/// type and tuple size from the file; `string_defaults` holds a string property's defaults.
struct IndexPairProperty {
  Attribute values{"", AttrType::Float32, 1, false, 0};
  std::vector<std::string> string_defaults;
};

/// A Houdini `indexpair` attribute (e.g. `boneCapture`, a skin's capture weights): per element
/// `entries` pairs of an index into a table of objects and a value. Kept so that Houdini files
/// round-trip it value for value; the deformer's curves and meshes, and the other formats, do
/// not hold it (`to_curves` refuses it, writers of other formats warn).
struct IndexPairAttribute {
  AttrDomain domain = AttrDomain::Point;
  std::string name;
  std::string scope = "public";
  /// Per element the `entries` indices (Int32 or Int64, tuple size `entries`) and values
  /// (Float32 or Float64, tuple size `entries * value_size`, pair after pair).
  Attribute index{"", AttrType::Int32, 1, false, 0};
  Attribute value{"", AttrType::Float32, 1, false, 0};
  int entries = 0;
  int value_size = 1;
  std::int64_t index_default = -1;
  double value_default = -1.0;
  /// The object table: `objects` entries, each property one tuple per object.
  std::int64_t objects = 0;
  std::vector<IndexPairProperty> properties;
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
  /// Houdini indexpair attributes of any domain (see IndexPairAttribute).
  std::vector<IndexPairAttribute> index_pairs;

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
/// `path` and the primitive when the geometry holds closed polygons, and naming the attribute
/// when it holds an indexpair attribute (curves cannot carry one; `drop_index_pairs` first).
CurveSet to_curves(const Geometry& geometry, const std::filesystem::path& path,
                   Warnings* r_warnings = nullptr);
/// Converts closed polygons to a mesh (indexpair attributes are not kept: a mesh is an input
/// of the deformer, never written). Throws IoError naming `path` and the primitive when a
/// primitive is an open curve or has fewer than 3 vertices.
Mesh to_mesh(const Geometry& geometry, const std::filesystem::path& path);

/// Curves as open polylines, each vertex on its own point.
Geometry from_curves(const CurveSet& curves);
/// A mesh as closed polygons.
Geometry from_mesh(const Mesh& mesh);

/// Removes every indexpair attribute, adding a warning naming each to `r_warnings`
/// (`--drop-unknown-attributes`).
void drop_index_pairs(Geometry& geometry, const std::filesystem::path& path, Warnings* r_warnings);

/// For writers of formats without indexpair attributes: a warning naming each one not written.
void warn_index_pairs_not_written(const Geometry& geometry, const std::filesystem::path& path,
                                  Warnings* r_warnings);

/// Checks internal consistency (sizes, index ranges); throws IoError naming `path`.
void validate_geometry(const Geometry& geometry, const std::filesystem::path& path);

}  // namespace hair::io
