#include "hair/io/formats.h"

#include "hair/io/file_util.h"
#include "hair/io/houdini.h"
#include "hair/io/usd.h"

namespace hair::io {
namespace {

bool is_houdini(const std::string& s) { return s == ".geo" || s == ".bgeo" || s == ".bgeo.sc"; }

}  // namespace

bool can_read_geometry(const std::filesystem::path& path) {
  const std::string s = format_suffix(path);
  return is_houdini(s) || s == ".obj" || s == ".tfx" || s == ".hair" || s == ".tfxmesh" || s == ".usda";
}

bool can_write_geometry(const std::filesystem::path& path) {
  const std::string s = format_suffix(path);
  return is_houdini(s) || s == ".obj" || s == ".vtp" || s == ".usda";
}

std::string readable_suffixes() { return ".geo .bgeo .bgeo.sc .obj .usda .tfx .hair .tfxmesh"; }
std::string writable_suffixes() { return ".geo .bgeo .bgeo.sc .obj .vtp .usda"; }

Geometry read_geometry(const std::filesystem::path& path, Warnings* r_warnings) {
  const std::string s = format_suffix(path);
  if (is_houdini(s)) return read_houdini(path, r_warnings);
  if (s == ".obj") return read_obj(path, r_warnings);
  if (s == ".tfx") return read_tressfx(path, r_warnings);
  if (s == ".hair") return read_cyhair(path);
  if (s == ".tfxmesh") return read_tfxmesh(path, r_warnings);
  if (s == ".usda") return read_usda(path, std::nullopt, r_warnings);
  if (s == ".pc2") throw IoError(path, "a .pc2 point cache holds positions only; it is read as skin animation (--skin-anim)");
  throw IoError(path, "unknown geometry format '" + s + "' (readable: " + readable_suffixes() + ")");
}

void write_geometry(const std::filesystem::path& path, const Geometry& geometry,
                    Warnings* r_warnings) {
  const std::string s = format_suffix(path);
  if (s == ".geo") return write_houdini(path, geometry, HoudiniEncoding::Ascii);
  if (s == ".bgeo") return write_houdini(path, geometry, HoudiniEncoding::Binary);
  if (s == ".bgeo.sc") return write_houdini(path, geometry, HoudiniEncoding::BinaryCompressed);
  if (s == ".obj") return write_file_atomic(path, encode_obj(geometry, path, r_warnings));
  if (s == ".vtp") return write_vtp(path, geometry, 0.0, r_warnings);
  if (s == ".usda") return write_usda(path, geometry, UsdOptions{}, r_warnings);
  throw IoError(path, "cannot write format '" + s + "' (writable: " + writable_suffixes() + ")");
}

CurveSet read_curves(const std::filesystem::path& path, Warnings* r_warnings) {
  return to_curves(read_geometry(path, r_warnings), path, r_warnings);
}

Mesh read_mesh(const std::filesystem::path& path, Warnings* r_warnings) {
  return to_mesh(read_geometry(path, r_warnings), path);
}

}  // namespace hair::io
