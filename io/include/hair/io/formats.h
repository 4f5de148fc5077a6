/// \file
/// One entry point per direction for every file format, chosen by the file name's suffix:
/// `.geo` `.bgeo` `.bgeo.sc` (Houdini, read/write), `.obj` (read/write), `.vtp` (write),
/// `.tfx` (TressFX 3/4), `.hair` (cyHair), `.tfxmesh` (TressFX mesh) read-only. Point caches
/// (`.pc2`, `.pc2.sc`) are frames of positions, not geometry: see `read_pc2`.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "hair/io/geometry.h"

namespace hair::io {

/// Whether `path`'s suffix names a format `read_geometry` understands / `write_geometry` writes.
bool can_read_geometry(const std::filesystem::path& path);
bool can_write_geometry(const std::filesystem::path& path);
/// The suffixes, for help texts and error messages.
std::string readable_suffixes();
std::string writable_suffixes();

/// Reads any supported geometry file. Throws IoError naming the file and the element at fault.
Geometry read_geometry(const std::filesystem::path& path, Warnings* r_warnings = nullptr);
/// The same on the bytes of a file already in memory; `path` gives the format (its suffix) and
/// names the bytes in errors.
Geometry read_geometry_bytes(std::span<const std::uint8_t> bytes, const std::filesystem::path& path,
                             Warnings* r_warnings = nullptr);
/// Writes `geometry` atomically in the format named by the suffix; a `.vtp` stores `time` as its
/// `TimeValue`. Throws IoError.
void write_geometry(const std::filesystem::path& path, const Geometry& geometry,
                    Warnings* r_warnings = nullptr, double time = 0.0);

/// Reads open curves (groom, guides). Throws IoError if the file holds anything else.
CurveSet read_curves(const std::filesystem::path& path, Warnings* r_warnings = nullptr);
/// Reads a polygon mesh (skin). Throws IoError if the file holds anything else.
Mesh read_mesh(const std::filesystem::path& path, Warnings* r_warnings = nullptr);

// Individual formats (used by read_geometry / write_geometry).

Geometry read_obj(const std::filesystem::path& path, Warnings* r_warnings = nullptr);
/// The readers on bytes already in memory (`path` names them in errors).
Geometry read_obj_bytes(std::span<const std::uint8_t> bytes, const std::filesystem::path& path,
                        Warnings* r_warnings = nullptr);
std::string encode_obj(const Geometry& geometry, const std::filesystem::path& path,
                       Warnings* r_warnings = nullptr);
Geometry read_tressfx(const std::filesystem::path& path, Warnings* r_warnings = nullptr);
Geometry read_tressfx_bytes(std::span<const std::uint8_t> bytes, const std::filesystem::path& path,
                            Warnings* r_warnings = nullptr);
Geometry read_tfxmesh(const std::filesystem::path& path, Warnings* r_warnings = nullptr);
Geometry read_tfxmesh_bytes(std::span<const std::uint8_t> bytes, const std::filesystem::path& path,
                            Warnings* r_warnings = nullptr);
Geometry read_cyhair(const std::filesystem::path& path);
Geometry read_cyhair_bytes(std::span<const std::uint8_t> bytes, const std::filesystem::path& path);

/// Writes polylines, polygons and every attribute as VTK XML PolyData (`.vtp`, appended, LZ4).
/// `time` is stored as the `TimeValue` field. Array attributes become fixed-width arrays padded
/// with -1 (ints) or NaN (floats) plus a `<name>_count` array.
void write_vtp(const std::filesystem::path& path, const Geometry& geometry, double time,
               Warnings* r_warnings = nullptr);

/// One data set of a `.pvd` collection.
struct PvdEntry {
  double time = 0.0;
  /// Path of the `.vtp`, relative to the `.pvd`'s folder.
  std::string file;
};
/// Writes a ParaView collection file listing `entries`.
void write_pvd(const std::filesystem::path& path, std::span<const PvdEntry> entries);

/// Frames of point positions from a PC2 point cache.
struct PointCache {
  int points_num = 0;
  float start_frame = 0.0f;
  float sample_rate = 1.0f;
  int samples_num = 0;
  /// samples_num * points_num positions, sample-major.
  std::vector<Vec3f> positions;

  std::span<const Vec3f> sample(int sample_i) const {
    return std::span<const Vec3f>(positions).subspan(
        static_cast<std::size_t>(sample_i) * points_num, points_num);
  }
};
/// Reads a `.pc2` file, or a `.pc2.sc` one (the same bytes in a blosc container, as Houdini
/// compresses `.bgeo.sc`).
PointCache read_pc2(const std::filesystem::path& path);
/// Whether `path` names a point cache (`.pc2` or `.pc2.sc`).
bool is_point_cache(const std::filesystem::path& path);
PointCache read_pc2_bytes(std::span<const std::uint8_t> bytes, const std::filesystem::path& path);

}  // namespace hair::io
