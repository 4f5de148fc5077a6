/// \file
/// Houdini geometry files: `.geo` (ASCII JSON), `.bgeo` (binary JSON) and `.bgeo.sc` (binary
/// JSON in blosc-compressed "scf1" blocks). The encoding is recognised from the content, so a
/// misnamed file still reads. Polygons and polylines are supported (run and single forms, long
/// and compact key names); any other primitive type is an error that names it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

#include "hair/io/geometry.h"

namespace hair::io {

enum class HoudiniEncoding {
  Ascii,             ///< .geo: JSON text, long key names, values as tuples
  Binary,            ///< .bgeo: binary JSON, compact run names, paged values
  BinaryCompressed,  ///< .bgeo.sc: .bgeo inside scf1 blosc/LZ4 blocks
};

/// What the readers do with an attribute of a type hairdeform does not read: an error naming it
/// (the default), or, once this is set, drop it with a warning naming it
/// (`--drop-unknown-attributes`). With it set, `read_curves` also drops indexpair attributes,
/// which curves cannot carry. A setting of the program, made once before reading.
void set_drop_unknown_attributes(bool drop);
bool drop_unknown_attributes();

/// Reads a Houdini file. Throws IoError naming `path` and the element at fault.
Geometry read_houdini(const std::filesystem::path& path, Warnings* r_warnings = nullptr);
/// Same from bytes already in memory; `path` is only used in messages.
Geometry read_houdini_bytes(std::span<const std::uint8_t> bytes, const std::filesystem::path& path,
                            Warnings* r_warnings = nullptr);

/// Returns the file content for `geometry` in `encoding`. Output is deterministic (no
/// timestamps or host names). Throws IoError naming `path` (used only in messages).
std::vector<std::uint8_t> encode_houdini(const Geometry& geometry, HoudiniEncoding encoding,
                                         const std::filesystem::path& path = "<memory>");
/// Writes `geometry` atomically to `path`.
void write_houdini(const std::filesystem::path& path, const Geometry& geometry,
                   HoudiniEncoding encoding);

}  // namespace hair::io
