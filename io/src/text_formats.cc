// Text formats: Wavefront OBJ (read/write), TressFX .tfxmesh (read) and ParaView .pvd
// collections (write). Errors name the line.
#include <charconv>
#include <cmath>
#include <sstream>
#include <string_view>

#include "hair/io/file_util.h"
#include "hair/io/formats.h"

namespace hair::io {
namespace {

/// Splits text into lines without copying; tracks the 1-based line number.
class LineReader {
 public:
  explicit LineReader(std::span<const std::uint8_t> bytes)
      : text_(reinterpret_cast<const char*>(bytes.data()), bytes.size()) {}
  bool next(std::string_view& r_line) {
    if (pos_ >= text_.size()) return false;
    const std::size_t end = text_.find('\n', pos_);
    const std::size_t stop = end == std::string_view::npos ? text_.size() : end;
    r_line = text_.substr(pos_, stop - pos_);
    if (!r_line.empty() && r_line.back() == '\r') r_line.remove_suffix(1);
    pos_ = stop + 1;
    ++line_;
    return true;
  }
  int line() const { return line_; }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  int line_ = 0;
};

std::string_view next_word(std::string_view& s) {
  std::size_t b = 0;
  while (b < s.size() && (s[b] == ' ' || s[b] == '\t')) ++b;
  std::size_t e = b;
  while (e < s.size() && s[e] != ' ' && s[e] != '\t') ++e;
  const std::string_view word = s.substr(b, e - b);
  s.remove_prefix(e);
  return word;
}

template <class T>
bool parse_number(std::string_view word, T& r_value) {
  if (word.empty()) return false;
  if (word.front() == '+') word.remove_prefix(1);
  const auto result = std::from_chars(word.data(), word.data() + word.size(), r_value);
  return result.ec == std::errc() && result.ptr == word.data() + word.size();
}

class LineError {
 public:
  LineError(const std::filesystem::path& path, int line) : path_(path), line_(line) {}
  [[noreturn]] void operator()(const std::string& what) const {
    throw IoError(path_, "line " + std::to_string(line_) + ": " + what);
  }

 private:
  const std::filesystem::path& path_;
  int line_;
};

Geometry finish(std::vector<float> positions, std::vector<int> vertex_points,
                std::vector<int> prim_offsets, std::vector<std::uint8_t> closed) {
  Geometry g;
  const auto points = static_cast<std::int64_t>(positions.size() / 3);
  g.points = AttributeSet(points);
  Attribute& p = g.points.add("P", AttrType::Float32, 3);
  p.set_qualifier("point");
  p.set_values(std::move(positions));
  g.vertices = AttributeSet(static_cast<std::int64_t>(vertex_points.size()));
  g.vertex_points = std::move(vertex_points);
  g.prims = AttributeSet(static_cast<std::int64_t>(closed.size()));
  g.prim_offsets = std::move(prim_offsets);
  g.prim_closed = std::move(closed);
  return g;
}

void append_float(std::string& out, float v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  out.append(buf, r.ptr);
}

}  // namespace

Geometry read_obj(const std::filesystem::path& path, Warnings* r_warnings) {
  return read_obj_bytes(read_file_bytes(path), path, r_warnings);
}

Geometry read_obj_bytes(std::span<const std::uint8_t> bytes, const std::filesystem::path& path,
                        Warnings* r_warnings) {
  LineReader lines(bytes);
  std::vector<float> positions;
  std::vector<int> vertex_points;
  std::vector<int> offsets{0};
  std::vector<std::uint8_t> closed;
  bool ignored_attributes = false;
  std::string_view line;
  while (lines.next(line)) {
    const LineError fail(path, lines.line());
    std::string_view rest = line;
    const std::string_view tag = next_word(rest);
    if (tag.empty() || tag.front() == '#') continue;
    if (tag == "v") {
      for (int c = 0; c < 3; ++c) {
        float x = 0.0f;
        const std::string_view w = next_word(rest);
        if (!parse_number(w, x)) fail("vertex coordinate " + quote(w) + " is not a number");
        if (!std::isfinite(x)) fail("vertex coordinate is not finite");
        positions.push_back(x);
      }
    } else if (tag == "f" || tag == "l") {
      const bool is_face = tag == "f";
      const std::int64_t points_so_far = static_cast<std::int64_t>(positions.size() / 3);
      int n = 0;
      for (std::string_view w = next_word(rest); !w.empty(); w = next_word(rest)) {
        const std::string_view first = w.substr(0, w.find('/'));
        std::int64_t index = 0;
        if (!parse_number(first, index) || index == 0) {
          fail("vertex reference " + quote(w) + " is not a valid index");
        }
        const std::int64_t point = index > 0 ? index - 1 : points_so_far + index;
        if (point < 0 || point >= points_so_far) {
          fail("vertex reference " + std::to_string(index) +
               " names a vertex not defined before it (" + std::to_string(points_so_far) +
               " so far)");
        }
        if (w.find('/') != std::string_view::npos) ignored_attributes = true;
        vertex_points.push_back(static_cast<int>(point));
        ++n;
      }
      if (is_face && n < 3)
        fail("face with " + std::to_string(n) + " vertices; at least 3 are needed");
      if (!is_face && n < 1) fail("line without vertices");
      offsets.push_back(offsets.back() + n);
      closed.push_back(is_face ? 1 : 0);
    } else if (tag == "vt" || tag == "vn" || tag == "vp") {
      ignored_attributes = true;
    }
    // g, o, s, usemtl, mtllib and other statements carry no geometry.
  }
  if (ignored_attributes && r_warnings != nullptr) {
    r_warnings->push_back(path.string() + ": OBJ texture coordinates and normals are not read");
  }
  return finish(std::move(positions), std::move(vertex_points), std::move(offsets),
                std::move(closed));
}

std::string encode_obj(const Geometry& geometry, const std::filesystem::path& path,
                       Warnings* r_warnings) {
  const std::vector<Vec3f> positions = positions_of(geometry, path);
  warn_index_pairs_not_written(geometry, path, r_warnings);
  std::string out = "# written by hairdeform " HAIR_VERSION "\n";
  out.reserve(positions.size() * 30 + geometry.vertex_points.size() * 8);
  for (const Vec3f& p : positions) {
    if (!p.allFinite()) throw IoError(path, "OBJ cannot hold NaN or infinite positions");
    out += "v ";
    append_float(out, p.x());
    out += ' ';
    append_float(out, p.y());
    out += ' ';
    append_float(out, p.z());
    out += '\n';
  }
  for (int prim = 0; prim < geometry.prims_num(); ++prim) {
    const int n = geometry.prim_offsets[prim + 1] - geometry.prim_offsets[prim];
    if (geometry.prim_closed[prim] && n < 3) {
      throw IoError(path, "primitive " + std::to_string(prim) + " is a closed polygon of " +
                              std::to_string(n) + " vertices; OBJ faces need at least 3");
    }
    if (n < 1) throw IoError(path, "primitive " + std::to_string(prim) + " has no vertices");
    out += geometry.prim_closed[prim] ? "f" : "l";
    for (int v = geometry.prim_offsets[prim]; v < geometry.prim_offsets[prim + 1]; ++v) {
      out += ' ';
      out += std::to_string(geometry.vertex_points[v] + 1);
    }
    out += '\n';
  }
  std::size_t dropped = 0;
  for (AttrDomain d :
       {AttrDomain::Point, AttrDomain::Vertex, AttrDomain::Primitive, AttrDomain::Detail}) {
    for (const Attribute& a : geometry.attributes(d).all()) dropped += a.name() != "P";
  }
  if (dropped > 0 && r_warnings != nullptr) {
    r_warnings->push_back(path.string() + ": OBJ holds positions only; " + std::to_string(dropped) +
                          " attribute(s) not written");
  }
  return out;
}

Geometry read_tfxmesh(const std::filesystem::path& path, Warnings* r_warnings) {
  return read_tfxmesh_bytes(read_file_bytes(path), path, r_warnings);
}

Geometry read_tfxmesh_bytes(std::span<const std::uint8_t> bytes, const std::filesystem::path& path,
                            Warnings* r_warnings) {
  (void)r_warnings;
  LineReader lines(bytes);
  std::string_view line;
  const auto next_content = [&](std::string_view& r) {
    while (lines.next(r)) {
      std::string_view probe = r;
      const std::string_view w = next_word(probe);
      if (!w.empty() && w.front() != '#') return true;
    }
    return false;
  };
  const auto read_count = [&](std::string_view key, std::size_t min_line) {
    if (!next_content(line))
      throw IoError(path, "missing '" + std::string(key) + "' (file truncated?)");
    const LineError fail(path, lines.line());
    std::string_view rest = line;
    if (next_word(rest) != key) fail("expected '" + std::string(key) + "'");
    std::int64_t n = 0;
    if (!parse_number(next_word(rest), n) || n < 0) fail("bad count");
    // Every element takes a line of its own of at least `min_line` bytes: a count past what the
    // file's size can hold is corrupt, and is refused before anything is allocated for it.
    if (n > static_cast<std::int64_t>(bytes.size() / min_line))
      fail("count " + std::to_string(n) + " is more than the file's " +
           std::to_string(bytes.size()) + " bytes could hold");
    return n;
  };
  // A bone line is at least "0 a"; a vertex line holds 15 numbers (index, position, normal,
  // 4 bones, 4 weights) with a space or newline after each.
  const std::int64_t bones = read_count("numOfBones", 4);
  for (std::int64_t b = 0; b < bones; ++b) {
    if (!next_content(line)) throw IoError(path, "file ends inside the bone list");
  }
  const std::int64_t vertices = read_count("numOfVertices", 30);
  std::vector<float> positions(vertices * 3);
  std::vector<float> normals(vertices * 3);
  std::vector<std::int32_t> joints(vertices * 4);
  std::vector<float> weights(vertices * 4);
  for (std::int64_t v = 0; v < vertices; ++v) {
    if (!next_content(line))
      throw IoError(path, "file ends inside the vertex list (vertex " + std::to_string(v) + ")");
    const LineError fail(path, lines.line());
    std::string_view rest = line;
    std::int64_t index = 0;
    if (!parse_number(next_word(rest), index) || index != v)
      fail("expected vertex " + std::to_string(v));
    for (int c = 0; c < 3; ++c) {
      if (!parse_number(next_word(rest), positions[v * 3 + c])) fail("bad vertex position");
    }
    for (int c = 0; c < 3; ++c) {
      if (!parse_number(next_word(rest), normals[v * 3 + c])) fail("bad vertex normal");
    }
    for (int c = 0; c < 4; ++c) {
      if (!parse_number(next_word(rest), joints[v * 4 + c]) || joints[v * 4 + c] < 0 ||
          joints[v * 4 + c] >= std::max<std::int64_t>(bones, 1)) {
        fail("bad joint index");
      }
    }
    for (int c = 0; c < 4; ++c) {
      if (!parse_number(next_word(rest), weights[v * 4 + c])) fail("bad joint weight");
    }
  }
  const std::int64_t triangles = read_count("numOfTriangles", 8);  // "0 0 0 0"
  std::vector<int> corners(triangles * 3);
  std::vector<int> offsets(triangles + 1);
  for (std::int64_t t = 0; t < triangles; ++t) {
    if (!next_content(line))
      throw IoError(path,
                    "file ends inside the triangle list (triangle " + std::to_string(t) + ")");
    const LineError fail(path, lines.line());
    std::string_view rest = line;
    std::int64_t index = 0;
    if (!parse_number(next_word(rest), index)) fail("bad triangle index");
    for (int c = 0; c < 3; ++c) {
      std::int64_t v = 0;
      if (!parse_number(next_word(rest), v) || v < 0 || v >= vertices) {
        fail("triangle " + std::to_string(t) + " names a vertex outside 0.." +
             std::to_string(vertices - 1));
      }
      corners[t * 3 + c] = static_cast<int>(v);
    }
    offsets[t + 1] = static_cast<int>((t + 1) * 3);
  }
  for (float x : positions) {
    if (!std::isfinite(x)) throw IoError(path, "a vertex position is not finite");
  }
  Geometry g = finish(std::move(positions), std::move(corners), std::move(offsets),
                      std::vector<std::uint8_t>(triangles, 1));
  Attribute& n = g.points.add("N", AttrType::Float32, 3);
  n.set_qualifier("normal");
  n.set_values(std::move(normals));
  g.points.add("bone_indices", AttrType::Int32, 4).set_values(std::move(joints));
  g.points.add("bone_weights", AttrType::Float32, 4).set_values(std::move(weights));
  return g;
}

void write_pvd(const std::filesystem::path& path, std::span<const PvdEntry> entries) {
  std::ostringstream out;
  out.precision(17);
  out << "<?xml version=\"1.0\"?>\n"
         "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
         "  <Collection>\n";
  for (const PvdEntry& e : entries) {
    std::string file;
    for (const char c : e.file) {
      switch (c) {
        case '&':
          file += "&amp;";
          break;
        case '<':
          file += "&lt;";
          break;
        case '>':
          file += "&gt;";
          break;
        case '"':
          file += "&quot;";
          break;
        default:
          file += c;
      }
    }
    out << "    <DataSet timestep=\"" << e.time << "\" group=\"\" part=\"0\" file=\"" << file
        << "\"/>\n";
  }
  out << "  </Collection>\n</VTKFile>\n";
  write_file_atomic(path, out.str());
}

}  // namespace hair::io
