// Read-only hair and cache formats: TressFX .tfx (3 and 4), cyHair .hair, PC2 point caches.
// Layouts in docs/DESIGN.md, "File layouts"; every field is bounds-checked before it is read.
#include <cmath>

#include "binary_cursor.h"
#include "hair/io/file_util.h"
#include "hair/io/formats.h"
#include "scf.h"

namespace hair::io {
namespace {

Geometry open_curves(std::int64_t strands, std::int64_t points_per_strand) {
  Geometry g;
  const std::int64_t points = strands * points_per_strand;
  g.vertex_points.resize(points);
  for (std::int64_t i = 0; i < points; ++i) g.vertex_points[i] = static_cast<int>(i);
  g.prim_offsets.resize(strands + 1);
  for (std::int64_t s = 0; s <= strands; ++s)
    g.prim_offsets[s] = static_cast<int>(s * points_per_strand);
  g.prim_closed.assign(strands, 0);
  g.points = AttributeSet(points);
  g.vertices = AttributeSet(points);
  g.prims = AttributeSet(strands);
  return g;
}

Attribute& add_positions(Geometry& g) {
  Attribute& p = g.points.add("P", AttrType::Float32, 3);
  p.set_qualifier("point");
  return p;
}

void check_finite(std::span<const float> values, int k, const std::filesystem::path& path,
                  const char* what) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      throw IoError(path, std::string(what) + " of point " + std::to_string(i / k) +
                              " is not a finite number");
    }
  }
}

}  // namespace

Geometry read_tressfx_bytes(std::span<const std::uint8_t> bytes, const std::filesystem::path& path,
                            Warnings* r_warnings) {
  const BinaryCursor in(bytes, path);
  const float version = in.at<float>(0, "version");
  const std::uint32_t strands = in.at<std::uint32_t>(4, "strand count");
  const std::uint32_t per_strand = in.at<std::uint32_t>(8, "points per strand");
  if (version != 3.0f && version != 4.0f) {
    throw IoError(path, "not a TressFX file (version field is " + std::to_string(version) +
                            ", expected 3 or 4)");
  }
  if (strands == 0 || per_strand < 2 || per_strand > 4096) {
    throw IoError(path, "implausible header: " + std::to_string(strands) + " strands of " +
                            std::to_string(per_strand) + " points");
  }
  const std::uint64_t points = std::uint64_t{strands} * per_strand;
  if (points > (1u << 31) - 1) throw IoError(path, "too many points");
  const bool v4 = version == 4.0f;
  const std::uint32_t positions_at = in.at<std::uint32_t>(v4 ? 12 : 144, "positions offset");
  const int stride = v4 ? 4 : 3;
  in.require(positions_at, points * stride * 4, "the strand positions");
  Geometry g = open_curves(strands, per_strand);
  std::span<float> p = add_positions(g).values_for_write<float>();
  std::vector<float> inverse_mass;
  if (v4) inverse_mass.resize(points);
  for (std::uint64_t i = 0; i < points; ++i) {
    for (int c = 0; c < 3; ++c) {
      p[3 * i + c] = in.at<float>(positions_at + (i * stride + c) * 4, "position");
    }
    if (v4) inverse_mass[i] = in.at<float>(positions_at + (i * stride + 3) * 4, "inverse mass");
  }
  check_finite(p, 3, path, "position");
  if (v4) g.points.add("inverse_mass", AttrType::Float32, 1).set_values(std::move(inverse_mass));
  if (v4) {
    const std::uint32_t strand_uv_at = in.at<std::uint32_t>(16, "strand uv offset");
    if (strand_uv_at != 0) {
      in.require(strand_uv_at, std::uint64_t{strands} * 8, "the strand uvs");
      Attribute& uv = g.prims.add("uv", AttrType::Float32, 2);
      uv.set_qualifier("texturecoord");
      std::span<float> values = uv.values_for_write<float>();
      for (std::uint64_t i = 0; i < std::uint64_t{strands} * 2; ++i) {
        values[i] = in.at<float>(strand_uv_at + i * 4, "strand uv");
      }
    }
    const char* names[] = {"vertex uv", "thickness", "colour"};
    for (int f = 0; f < 3; ++f) {
      if (in.at<std::uint32_t>(20 + 4 * f, "offset") != 0 && r_warnings != nullptr) {
        r_warnings->push_back(path.string() + ": TressFX " + names[f] + " data is not read");
      }
    }
  } else {
    const char* names[] = {"thickness", "strand uv", "vertex colour", "guide index", "vertex uv"};
    for (int f = 0; f < 5; ++f) {
      if (in.at<std::uint32_t>(148 + 4 * f, "offset") != 0 && r_warnings != nullptr) {
        r_warnings->push_back(path.string() + ": TressFX " + names[f] + " data is not read");
      }
    }
  }
  return g;
}

Geometry read_tressfx(const std::filesystem::path& path, Warnings* r_warnings) {
  return read_tressfx_bytes(read_file_bytes(path), path, r_warnings);
}

Geometry read_cyhair_bytes(std::span<const std::uint8_t> bytes, const std::filesystem::path& path) {
  const BinaryCursor in(bytes, path);
  in.require(0, 128, "the 128-byte header");
  if (std::memcmp(bytes.data(), "HAIR", 4) != 0)
    throw IoError(path, "not a cyHair file (no HAIR signature)");
  const std::uint32_t strands = in.at<std::uint32_t>(4, "strand count");
  const std::uint32_t points = in.at<std::uint32_t>(8, "point count");
  const std::uint32_t flags = in.at<std::uint32_t>(12, "flags");
  const std::uint32_t default_segments = in.at<std::uint32_t>(16, "default segments");
  const float default_thickness = in.at<float>(20, "default thickness");
  if (points > (1u << 31) - 1 || strands > points) {
    throw IoError(path, "implausible header: " + std::to_string(strands) + " strands, " +
                            std::to_string(points) + " points");
  }
  if ((flags & 2u) == 0) throw IoError(path, "the file has no point array (flag bit 1 unset)");
  // The point array alone takes 12 bytes a point: a header claiming more than the file holds is
  // refused before the per-strand and per-point arrays are allocated.
  in.require(128, std::uint64_t{points} * 12,
             "the point array of " + std::to_string(points) + " points the header gives");
  std::size_t at = 128;
  std::vector<int> counts(strands);
  std::uint64_t total = 0;
  if (flags & 1u) {
    in.require(at, std::uint64_t{strands} * 2, "the segment counts");
    for (std::uint32_t s = 0; s < strands; ++s) {
      counts[s] = in.at<std::uint16_t>(at + 2 * s, "segments") + 1;
      total += counts[s];
    }
    at += std::size_t{strands} * 2;
  } else {
    std::fill(counts.begin(), counts.end(), static_cast<int>(default_segments + 1));
    total = std::uint64_t{strands} * (default_segments + 1);
  }
  if (total != points) {
    throw IoError(path, "strands hold " + std::to_string(total) + " points, the header says " +
                            std::to_string(points));
  }
  Geometry g = open_curves(0, 0);
  g.vertex_points.resize(points);
  for (std::uint32_t i = 0; i < points; ++i) g.vertex_points[i] = static_cast<int>(i);
  g.prim_offsets.assign(1, 0);
  for (const int c : counts) g.prim_offsets.push_back(g.prim_offsets.back() + c);
  g.prim_closed.assign(strands, 0);
  g.points = AttributeSet(points);
  g.vertices = AttributeSet(points);
  g.prims = AttributeSet(strands);
  const auto read_floats = [&](int k, const char* what) {
    in.require(at, std::uint64_t{points} * k * 4, std::string("the ") + what + " array");
    std::vector<float> v(std::size_t{points} * k);
    if (!v.empty()) std::memcpy(v.data(), bytes.data() + at, v.size() * 4);
    at += v.size() * 4;
    return v;
  };
  std::vector<float> p = read_floats(3, "point");
  check_finite(p, 3, path, "position");
  Attribute& pa = add_positions(g);
  pa.set_values(std::move(p));
  Attribute& width = g.points.add("width", AttrType::Float32, 1);
  if (flags & 4u) {
    width.set_values(read_floats(1, "thickness"));
  } else {
    width.set_values(std::vector<float>(points, default_thickness));
  }
  if (flags & 8u) {
    std::vector<float> t = read_floats(1, "transparency");
    for (float& x : t) x = 1.0f - x;
    g.points.add("Alpha", AttrType::Float32, 1).set_values(std::move(t));
  }
  if (flags & 16u) {
    Attribute& cd = g.points.add("Cd", AttrType::Float32, 3);
    cd.set_qualifier("color");
    cd.set_values(read_floats(3, "colour"));
  }
  return g;
}

Geometry read_cyhair(const std::filesystem::path& path) {
  return read_cyhair_bytes(read_file_bytes(path), path);
}

PointCache read_pc2_bytes(std::span<const std::uint8_t> bytes, const std::filesystem::path& path) {
  const BinaryCursor in(bytes, path);
  in.require(0, 32, "the 32-byte header");
  if (std::memcmp(bytes.data(), "POINTCACHE2\0", 12) != 0) {
    throw IoError(path, "not a PC2 point cache (no POINTCACHE2 signature)");
  }
  PointCache cache;
  const std::int32_t version = in.at<std::int32_t>(12, "version");
  cache.points_num = in.at<std::int32_t>(16, "point count");
  cache.start_frame = in.at<float>(20, "start frame");
  cache.sample_rate = in.at<float>(24, "sample rate");
  cache.samples_num = in.at<std::int32_t>(28, "sample count");
  if (version != 1) throw IoError(path, "unsupported PC2 version " + std::to_string(version));
  if (cache.points_num <= 0 || cache.samples_num <= 0) {
    throw IoError(path, "implausible header: " + std::to_string(cache.points_num) + " points, " +
                            std::to_string(cache.samples_num) + " samples");
  }
  const std::uint64_t values =
      std::uint64_t(cache.points_num) * std::uint64_t(cache.samples_num) * 3;
  in.require(32, values * 4, "the samples");
  if (32 + values * 4 != bytes.size()) {
    throw IoError(path, "file has " + std::to_string(bytes.size()) + " bytes, the header implies " +
                            std::to_string(32 + values * 4));
  }
  cache.positions.resize(values / 3);
  if (values > 0)
    std::memcpy(static_cast<void*>(cache.positions.data()), bytes.data() + 32, values * 4);
  for (std::size_t i = 0; i < cache.positions.size(); ++i) {
    if (!cache.positions[i].allFinite()) {
      throw IoError(path, "sample " + std::to_string(i / cache.points_num) + ", point " +
                              std::to_string(i % cache.points_num) + " is not finite");
    }
  }
  return cache;
}

PointCache read_pc2(const std::filesystem::path& path) {
  return naming_out_of_memory(path, "while reading it", [&] {
    std::vector<std::uint8_t> bytes = read_file_bytes(path);
    if (format_suffix(path) == ".pc2.sc") {
      try {
        bytes = scf::decompress(bytes);
      } catch (const scf::CorruptError& e) {
        throw IoError(path, std::string("blosc container: ") + e.what());
      }
    }
    return read_pc2_bytes(bytes, path);
  });
}

bool is_point_cache(const std::filesystem::path& path) {
  const std::string s = format_suffix(path);
  return s == ".pc2" || s == ".pc2.sc";
}

}  // namespace hair::io
