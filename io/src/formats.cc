#include "hair/io/formats.h"

#include "hair/io/exr.h"
#include "hair/io/file_util.h"
#include "hair/io/houdini.h"
#include "hair/io/usd.h"

namespace hair::io {
namespace {

bool is_houdini(const std::string& s) { return s == ".geo" || s == ".bgeo" || s == ".bgeo.sc"; }

/// "while reading it (a 6.0 MB file)" for an out-of-memory message.
std::string reading(const std::filesystem::path& path) {
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) return "while reading it";
  return "while reading it (a " + byte_size(static_cast<double>(size)) + " file)";
}

std::string writing(const Geometry& geometry) {
  return "while writing it (" + std::to_string(geometry.points_num()) + " points, " +
         std::to_string(geometry.prims_num()) + " primitives)";
}

}  // namespace

#if !HAIR_IO_WITH_VTK
void write_vtp(const std::filesystem::path& path, const Geometry&, double, Warnings*) {
  throw IoError(path, "cannot write .vtp: this hair::io was built without VTK (HAIR_WITH_VTK=OFF)");
}
#endif

#if !HAIR_IO_WITH_OPENEXR
void write_exr(const std::filesystem::path& path, const ExrImage&) {
  throw IoError(
      path, "cannot write .exr: this hair::io was built without OpenEXR (HAIR_WITH_OPENEXR=OFF)");
}
#endif

bool can_read_geometry(const std::filesystem::path& path) {
  const std::string s = format_suffix(path);
  return is_houdini(s) || s == ".obj" || s == ".tfx" || s == ".hair" || s == ".tfxmesh" ||
         s == ".usda";
}

bool can_write_geometry(const std::filesystem::path& path) {
  const std::string s = format_suffix(path);
  return is_houdini(s) || s == ".obj" || (s == ".vtp" && HAIR_IO_WITH_VTK) || s == ".usda";
}

std::string readable_suffixes() { return ".geo .bgeo .bgeo.sc .obj .usda .tfx .hair .tfxmesh"; }
std::string writable_suffixes() {
  return HAIR_IO_WITH_VTK ? ".geo .bgeo .bgeo.sc .obj .vtp .usda"
                          : ".geo .bgeo .bgeo.sc .obj .usda";
}

Geometry read_geometry_bytes(std::span<const std::uint8_t> bytes, const std::filesystem::path& path,
                             Warnings* r_warnings) {
  const std::string s = format_suffix(path);
  if (is_houdini(s)) return read_houdini_bytes(bytes, path, r_warnings);
  if (s == ".obj") return read_obj_bytes(bytes, path, r_warnings);
  if (s == ".tfx") return read_tressfx_bytes(bytes, path, r_warnings);
  if (s == ".hair") return read_cyhair_bytes(bytes, path);
  if (s == ".tfxmesh") return read_tfxmesh_bytes(bytes, path, r_warnings);
  if (s == ".usda") return UsdLayer(bytes, path).geometry(std::nullopt, r_warnings);
  if (is_point_cache(path))
    throw IoError(
        path,
        "a .pc2 point cache holds positions only; it is read as skin animation (--skin-anim)");
  throw IoError(path,
                "unknown geometry format '" + s + "' (readable: " + readable_suffixes() + ")");
}

Geometry read_geometry(const std::filesystem::path& path, Warnings* r_warnings) {
  return naming_out_of_memory(path, reading(path), [&] {
    if (!can_read_geometry(path)) return read_geometry_bytes({}, path, r_warnings);
    return read_geometry_bytes(read_file_bytes(path), path, r_warnings);
  });
}

void write_geometry(const std::filesystem::path& path, const Geometry& geometry,
                    Warnings* r_warnings, double time) {
  const std::string s = format_suffix(path);
  naming_out_of_memory(path, writing(geometry), [&] {
    if (s == ".geo") return write_houdini(path, geometry, HoudiniEncoding::Ascii);
    if (s == ".bgeo") return write_houdini(path, geometry, HoudiniEncoding::Binary);
    if (s == ".bgeo.sc") return write_houdini(path, geometry, HoudiniEncoding::BinaryCompressed);
    if (s == ".obj") return write_file_atomic(path, encode_obj(geometry, path, r_warnings));
    if (s == ".vtp") return write_vtp(path, geometry, time, r_warnings);
    if (s == ".usda") return write_usda(path, geometry, UsdOptions{}, r_warnings);
    throw IoError(path, "cannot write format '" + s + "' (writable: " + writable_suffixes() + ")");
  });
}

CurveSet read_curves(const std::filesystem::path& path, Warnings* r_warnings) {
  Geometry geometry = read_geometry(path, r_warnings);
  return naming_out_of_memory(path, reading(path), [&] {
    if (drop_unknown_attributes()) drop_index_pairs(geometry, path, r_warnings);
    return to_curves(geometry, path, r_warnings);
  });
}

Mesh read_mesh(const std::filesystem::path& path, Warnings* r_warnings) {
  Geometry geometry = read_geometry(path, r_warnings);
  return naming_out_of_memory(path, reading(path), [&] { return to_mesh(geometry, path); });
}

}  // namespace hair::io
