#include "hair/io/geometry.h"

#include <sstream>
#include <utility>

namespace hair::io {

const AttributeSet& Geometry::attributes(AttrDomain domain) const {
  switch (domain) {
    case AttrDomain::Point:
      return points;
    case AttrDomain::Vertex:
      return vertices;
    case AttrDomain::Primitive:
      return prims;
    case AttrDomain::Detail:
      return detail;
  }
  return detail;
}

AttributeSet& Geometry::attributes(AttrDomain domain) {
  return const_cast<AttributeSet&>(std::as_const(*this).attributes(domain));
}

bool Geometry::has_identity_topology() const {
  if (vertices_num() != points_num()) return false;
  for (std::size_t v = 0; v < vertex_points.size(); ++v) {
    if (vertex_points[v] != static_cast<int>(v)) return false;
  }
  return true;
}

std::vector<Vec3f> positions_of(const Geometry& geometry, const std::filesystem::path& path) {
  const Attribute* p = geometry.points.find("P");
  if (p == nullptr) throw IoError(path, "point attribute 'P' is missing");
  if (p->is_array() || !p->is_numeric() || (p->tuple_size() != 3 && p->tuple_size() != 4)) {
    throw IoError(path, "point attribute 'P' must be 3 (or 4) numbers per point");
  }
  const int k = p->tuple_size();
  std::vector<Vec3f> positions(geometry.points_num());
  const auto fill = [&](auto values) {
    for (std::size_t i = 0; i < positions.size(); ++i) {
      positions[i] = Vec3f(static_cast<float>(values[i * k]), static_cast<float>(values[i * k + 1]),
                           static_cast<float>(values[i * k + 2]));
    }
  };
  switch (p->type()) {
    case AttrType::Float32:
      fill(p->values<float>());
      break;
    case AttrType::Float64:
      fill(p->values<double>());
      break;
    case AttrType::Int32:
      fill(p->values<std::int32_t>());
      break;
    case AttrType::Int64:
      fill(p->values<std::int64_t>());
      break;
    case AttrType::String:
      break;
  }
  return positions;
}

CurveSet to_curves(const Geometry& geometry, const std::filesystem::path& path,
                   Warnings* r_warnings) {
  validate_geometry(geometry, path);
  if (!geometry.index_pairs.empty()) {
    const IndexPairAttribute& a = geometry.index_pairs.front();
    throw IoError(path, std::string(domain_name(a.domain)) + " attribute '" + a.name +
                            "' is a Houdini indexpair, which curves cannot carry through the "
                            "deformer (--drop-unknown-attributes drops it)");
  }
  for (int prim = 0; prim < geometry.prims_num(); ++prim) {
    if (geometry.prim_closed[prim]) {
      throw IoError(
          path, "primitive " + std::to_string(prim) + " is a closed polygon; expected open curves");
    }
  }
  const std::vector<Vec3f> point_positions = positions_of(geometry, path);
  std::vector<int> counts(geometry.prims_num());
  for (int prim = 0; prim < geometry.prims_num(); ++prim) {
    counts[prim] = geometry.prim_offsets[prim + 1] - geometry.prim_offsets[prim];
  }
  CurveSet curves(counts);
  // Curve points are the vertices in order; gather point data through vertex_points.
  const bool identity = geometry.has_identity_topology();
  if (!identity && r_warnings != nullptr) {
    r_warnings->push_back(path.string() +
                          ": curves share points or are out of point order; each curve gets its "
                          "own copy of its points");
  }
  std::vector<std::int64_t> vertex_point64(geometry.vertex_points.begin(),
                                           geometry.vertex_points.end());
  std::span<Vec3f> positions = curves.positions_for_write();
  for (std::size_t v = 0; v < vertex_point64.size(); ++v) {
    positions[v] = point_positions[vertex_point64[v]];
  }
  AttributeSet point_attrs = identity ? geometry.points : geometry.points.gather(vertex_point64);
  point_attrs.remove("P");
  for (const Attribute& a : geometry.vertices.all()) {
    if (point_attrs.contains(a.name())) {
      throw IoError(path, "attribute '" + a.name() +
                              "' exists on both points and vertices; rename one of them");
    }
    point_attrs.add(a);
  }
  curves.point_attributes() = std::move(point_attrs);
  curves.curve_attributes() = geometry.prims;
  curves.detail_attributes() = geometry.detail;
  if (r_warnings != nullptr && !geometry.groups.empty()) {
    std::string names;
    for (const Group& g : geometry.groups) names += (names.empty() ? "" : ", ") + g.name;
    r_warnings->push_back(path.string() + ": groups are not used by the deformer (" + names + ")");
  }
  return curves;
}

Mesh to_mesh(const Geometry& geometry, const std::filesystem::path& path) {
  validate_geometry(geometry, path);
  for (int prim = 0; prim < geometry.prims_num(); ++prim) {
    const int n = geometry.prim_offsets[prim + 1] - geometry.prim_offsets[prim];
    if (!geometry.prim_closed[prim]) {
      throw IoError(path, "primitive " + std::to_string(prim) +
                              " is an open curve; a skin mesh needs closed polygons");
    }
    if (n < 3) {
      throw IoError(path, "polygon " + std::to_string(prim) + " has " + std::to_string(n) +
                              " vertices; at least 3 are needed");
    }
  }
  Mesh mesh(positions_of(geometry, path), geometry.prim_offsets, geometry.vertex_points);
  mesh.point_attributes() = geometry.points;
  mesh.point_attributes().remove("P");
  mesh.corner_attributes() = geometry.vertices;
  mesh.face_attributes() = geometry.prims;
  mesh.detail_attributes() = geometry.detail;
  return mesh;
}

namespace {

Attribute position_attribute(std::span<const Vec3f> positions) {
  Attribute p("P", AttrType::Float32, 3, false, static_cast<std::int64_t>(positions.size()));
  p.set_qualifier("point");
  std::span<float> values = p.values_for_write<float>();
  for (std::size_t i = 0; i < positions.size(); ++i) {
    values[3 * i] = positions[i].x();
    values[3 * i + 1] = positions[i].y();
    values[3 * i + 2] = positions[i].z();
  }
  return p;
}

}  // namespace

Geometry from_curves(const CurveSet& curves) {
  Geometry g;
  g.vertex_points.resize(curves.points_num());
  for (int i = 0; i < curves.points_num(); ++i) g.vertex_points[i] = i;
  g.prim_offsets.assign(curves.offsets().begin(), curves.offsets().end());
  g.prim_closed.assign(curves.curves_num(), 0);
  g.points = AttributeSet(curves.points_num());
  g.points.add(position_attribute(curves.positions()));
  for (const Attribute& a : curves.point_attributes().all()) {
    if (a.name() != "P") g.points.add(a);
  }
  g.vertices = AttributeSet(curves.points_num());
  g.prims = curves.curve_attributes();
  g.detail = curves.detail_attributes();
  return g;
}

Geometry from_mesh(const Mesh& mesh) {
  Geometry g;
  g.vertex_points.assign(mesh.corner_points().begin(), mesh.corner_points().end());
  g.prim_offsets.assign(mesh.face_offsets().begin(), mesh.face_offsets().end());
  g.prim_closed.assign(mesh.faces_num(), 1);
  g.points = AttributeSet(mesh.points_num());
  g.points.add(position_attribute(mesh.positions()));
  for (const Attribute& a : mesh.point_attributes().all()) {
    if (a.name() != "P") g.points.add(a);
  }
  g.vertices = mesh.corner_attributes();
  g.prims = mesh.face_attributes();
  g.detail = mesh.detail_attributes();
  return g;
}

void validate_geometry(const Geometry& g, const std::filesystem::path& path) {
  const auto fail = [&](const std::string& what) { throw IoError(path, what); };
  if (g.prim_offsets.empty() || g.prim_offsets.front() != 0) fail("bad primitive offsets");
  if (g.prim_closed.size() != static_cast<std::size_t>(g.prims_num())) fail("bad primitive flags");
  if (g.prim_offsets.back() != g.vertices_num()) {
    fail("primitives use " + std::to_string(g.prim_offsets.back()) + " vertices, the file has " +
         std::to_string(g.vertices_num()));
  }
  for (int i = 0; i < g.prims_num(); ++i) {
    if (g.prim_offsets[i + 1] < g.prim_offsets[i]) fail("bad primitive offsets");
  }
  for (std::size_t v = 0; v < g.vertex_points.size(); ++v) {
    if (g.vertex_points[v] < 0 || g.vertex_points[v] >= g.points_num()) {
      fail("vertex " + std::to_string(v) + " names point " + std::to_string(g.vertex_points[v]) +
           ", but there are " + std::to_string(g.points_num()) + " points");
    }
  }
  if (g.vertices.size() != g.vertices_num() || g.prims.size() != g.prims_num() ||
      g.detail.size() != 1) {
    fail("attribute sizes do not match the element counts");
  }
  for (const IndexPairAttribute& a : g.index_pairs) {
    const std::int64_t n = g.attributes(a.domain).size();
    if (a.entries < 1 || a.value_size < 1 || a.index.size() != n || a.value.size() != n ||
        a.index.tuple_size() != a.entries || a.value.tuple_size() != a.entries * a.value_size) {
      fail("indexpair attribute '" + a.name + "' does not match its element count or entries");
    }
    for (const IndexPairProperty& p : a.properties) {
      if (p.values.size() != a.objects) {
        fail("indexpair attribute '" + a.name + "' property '" + p.values.name() +
             "' does not hold one value per object");
      }
    }
  }
}

void drop_index_pairs(Geometry& geometry, const std::filesystem::path& path, Warnings* r_warnings) {
  for (const IndexPairAttribute& a : geometry.index_pairs) {
    if (r_warnings != nullptr) {
      r_warnings->push_back(path.string() + ": " + std::string(domain_name(a.domain)) +
                            " attribute '" + a.name +
                            "' (Houdini indexpair) dropped (--drop-unknown-attributes)");
    }
  }
  geometry.index_pairs.clear();
}

void warn_index_pairs_not_written(const Geometry& geometry, const std::filesystem::path& path,
                                  Warnings* r_warnings) {
  if (r_warnings == nullptr) return;
  for (const IndexPairAttribute& a : geometry.index_pairs) {
    r_warnings->push_back(path.string() + ": " + std::string(domain_name(a.domain)) +
                          " attribute '" + a.name +
                          "' (Houdini indexpair) not written: only Houdini files hold it");
  }
}

}  // namespace hair::io
