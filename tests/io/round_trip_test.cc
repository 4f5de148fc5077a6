// Whatever a reader accepts, every writer that has a reader writes so that it reads back with the
// same values: every readable file of data/, and mutations of the smaller ones that a reader
// still accepts, through .bgeo, .bgeo.sc, .geo, .usda and .obj. (.vtp has no reader here; the
// VTK client checks it, tests/io/vtp_check.py.)
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <optional>
#include <random>
#include <set>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

#include "hair/io/error.h"
#include "hair/io/file_util.h"
#include "hair/io/formats.h"
#include "hair/io/houdini.h"
#include "hair/io/usd.h"
#include "scf.h"
#include "test_data.h"

namespace hair::io {
namespace {

namespace fs = std::filesystem;
using Bytes = std::vector<std::uint8_t>;

/// Files no larger than this are also mutated (the large TressFX grooms only round-trip).
constexpr std::uintmax_t kMutateBelow = 400 * 1024;
constexpr int kMutationsPerFile = 40;

std::vector<fs::path> readable_files() {
  std::vector<fs::path> files;
  for (const auto& entry : fs::recursive_directory_iterator(HAIR_DATA_DIR)) {
    if (entry.is_regular_file() && can_read_geometry(entry.path())) files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

Bytes as_bytes(const std::string& text) { return Bytes(text.begin(), text.end()); }

/// One random edit of `bytes`: a bit flipped, a byte set, inserted or deleted, a run copied
/// elsewhere, or (in text) a digit changed, so that numbers change but stay numbers.
Bytes mutate(const Bytes& bytes, std::mt19937& rng) {
  Bytes out = bytes;
  if (out.empty()) return out;
  const auto at = [&](std::size_t n) {
    return std::uniform_int_distribution<std::size_t>(0, n - 1)(rng);
  };
  switch (at(6)) {
    case 0:
      out[at(out.size())] ^= static_cast<std::uint8_t>(1u << at(8));
      break;
    case 1:
      out[at(out.size())] = static_cast<std::uint8_t>(at(256));
      break;
    case 2:
      out.insert(out.begin() + static_cast<std::ptrdiff_t>(at(out.size() + 1)),
                 static_cast<std::uint8_t>(at(256)));
      break;
    case 3:
      out.erase(out.begin() + static_cast<std::ptrdiff_t>(at(out.size())));
      break;
    case 4: {
      const std::size_t from = at(out.size());
      const std::size_t n = std::min<std::size_t>(1 + at(16), out.size() - from);
      const Bytes run(out.begin() + static_cast<std::ptrdiff_t>(from),
                      out.begin() + static_cast<std::ptrdiff_t>(from + n));
      out.insert(out.begin() + static_cast<std::ptrdiff_t>(at(out.size() + 1)), run.begin(),
                 run.end());
      break;
    }
    default: {
      std::vector<std::size_t> digits;
      for (std::size_t i = 0; i < out.size(); ++i)
        if (out[i] >= '0' && out[i] <= '9') digits.push_back(i);
      if (digits.empty()) return mutate(bytes, rng);
      out[digits[at(digits.size())]] = static_cast<std::uint8_t>('0' + at(10));
    }
  }
  return out;
}

std::set<std::string> warned_names(const Warnings& warnings) {
  std::set<std::string> names;
  for (const std::string& w : warnings) {
    const auto open = w.find(" '");
    const auto close = w.find("' ", open + 2);
    if (open != std::string::npos && close != std::string::npos)
      names.insert(w.substr(open + 2, close - open - 2));
  }
  return names;
}

/// Whether two values are the same: bit for bit, or both NaN (text formats write NaN as "nan",
/// which reads back as the one NaN, without the payload or sign bits a binary file may hold).
template <class T>
bool same_value(T x, T y) {
  if constexpr (std::is_floating_point_v<T>) {
    if (std::isnan(x) && std::isnan(y)) return true;
  }
  return std::memcmp(&x, &y, sizeof(T)) == 0;
}

/// The same name, type, tuple size and values (same_value); qualifiers are the format's.
bool same_values(const Attribute& a, const Attribute& b) {
  if (a.name() != b.name() || a.type() != b.type() || a.tuple_size() != b.tuple_size() ||
      a.size() != b.size() || a.is_array() != b.is_array() || a.values_num() != b.values_num())
    return false;
  if (a.is_array() &&
      !std::equal(a.array_offsets().begin(), a.array_offsets().end(), b.array_offsets().begin()))
    return false;
  if (!a.is_numeric()) {
    const auto sa = a.values<std::string>();
    const auto sb = b.values<std::string>();
    return std::equal(sa.begin(), sa.end(), sb.begin());
  }
  bool same = true;
  visit_numeric(a, [&](auto va) {
    using T = std::remove_const_t<typename decltype(va)::value_type>;
    const auto vb = b.values<T>();
    for (std::size_t i = 0; i < va.size() && same; ++i) same = same_value(va[i], vb[i]);
  });
  return same;
}

/// Where `b` first differs from `a`, for a failure message.
std::string first_difference(const Attribute& a, const Attribute& b) {
  if (a.type() != b.type() || a.tuple_size() != b.tuple_size() || a.size() != b.size())
    return std::string(type_name(a.type())) + "[" + std::to_string(a.tuple_size()) + "] x " +
           std::to_string(a.size()) + " against " + std::string(type_name(b.type())) + "[" +
           std::to_string(b.tuple_size()) + "] x " + std::to_string(b.size());
  if (!a.is_numeric()) return "strings differ";
  std::string out = "values differ";
  visit_numeric(a, [&](auto va) {
    using T = typename decltype(va)::value_type;
    const auto vb = b.values<std::remove_const_t<T>>();
    for (std::size_t i = 0; i < va.size() && i < vb.size(); ++i) {
      if (std::memcmp(&va[i], &vb[i], sizeof(T)) != 0) {
        out = "value " + std::to_string(i) + ": " + std::to_string(va[i]) + " against " +
              std::to_string(vb[i]);
        return;
      }
    }
  });
  return out;
}

/// `a` (an attribute of `g` on domain `d`) as the formats that keep a point per vertex (USD,
/// OBJ curves) hold it: a point attribute gathered to the vertices, unless every vertex already
/// has its own point.
Attribute per_vertex(const Geometry& g, const Attribute& a, AttrDomain d) {
  if (d != AttrDomain::Point || g.has_identity_topology()) return a;
  const std::vector<std::int64_t> points(g.vertex_points.begin(), g.vertex_points.end());
  return a.gather(points);
}

/// Curves and positions, bit for bit. With `point_per_vertex` (USD), `b` has a point per
/// vertex of `a`, which may share points or have points no curve uses (USD curves cannot).
void expect_same_shape(const Geometry& a, const Geometry& b, bool point_per_vertex,
                       const std::string& what) {
  EXPECT_EQ(a.prim_offsets, b.prim_offsets) << what;
  EXPECT_EQ(a.prim_closed, b.prim_closed) << what;
  const bool gathered = point_per_vertex && !a.has_identity_topology();
  if (gathered) {
    EXPECT_EQ(a.vertices_num(), b.points_num()) << what;
  } else {
    EXPECT_EQ(a.vertex_points, b.vertex_points) << what;
  }
  const Attribute* pa = a.points.find("P");
  const Attribute* pb = b.points.find("P");
  ASSERT_TRUE(pa != nullptr && pb != nullptr) << what;
  EXPECT_TRUE(same_values(gathered ? per_vertex(a, *pa, AttrDomain::Point) : *pa, *pb))
      << what << ": P differs";
}

/// The bytes `encode` writes, or nothing when the writer refuses the geometry: an IoError that
/// names the output file ("rt<suffix>: ...").
template <class Encode>
std::optional<Bytes> encoded(const std::string& what, const std::string& suffix, Encode&& encode) {
  try {
    return encode();
  } catch (const IoError& e) {
    EXPECT_EQ(e.path(), fs::path("rt" + suffix)) << what << ": " << e.what();
    return std::nullopt;
  }
}

/// Round trips `g` through every writer with a reader; `what` names the source in failures.
void round_trip(const Geometry& g, const std::string& what) {
  try {
    validate_geometry(g, what);
  } catch (const IoError&) {
    return;  // read, but not geometry the writers take (every caller of a reader validates)
  }
  // .bgeo: every attribute, group and value comes back; written again, the same bytes.
  const Bytes bgeo = encode_houdini(g, HoudiniEncoding::Binary, "rt.bgeo");
  const Geometry from_bgeo = read_houdini_bytes(bgeo, "rt.bgeo");
  test::expect_same_geometry(g, from_bgeo, what + " via .bgeo");
  EXPECT_EQ(encode_houdini(from_bgeo, HoudiniEncoding::Binary, "rt.bgeo"), bgeo) << what;

  const Bytes sc = encode_houdini(g, HoudiniEncoding::BinaryCompressed, "rt.bgeo.sc");
  test::expect_same_geometry(g, read_houdini_bytes(sc, "rt.bgeo.sc"), what + " via .bgeo.sc");

  // A writer may refuse a geometry its format cannot hold (an IoError naming the output: NaN
  // or text that is not UTF-8 in .geo, polygons in .usda); what it writes must read back.
  if (const auto geo = encoded(
          what, ".geo", [&] { return encode_houdini(g, HoudiniEncoding::Ascii, "rt.geo"); })) {
    test::expect_same_geometry(g, read_houdini_bytes(*geo, "rt.geo"), what + " via .geo");
  }

  // .usda: the shape bit for bit; every attribute it did not warn about, by name and value;
  // and written again from what it read, the same text.
  Warnings warnings;
  if (const auto usda = encoded(what, ".usda", [&] {
        return as_bytes(encode_usda(g, UsdOptions{}, "rt.usda", &warnings));
      })) {
    const Geometry back = UsdLayer(*usda, "rt.usda").geometry();
    expect_same_shape(g, back, true, what + " via .usda");
    const std::set<std::string> skipped = warned_names(warnings);
    for (const AttrDomain d :
         {AttrDomain::Point, AttrDomain::Vertex, AttrDomain::Primitive, AttrDomain::Detail}) {
      for (const Attribute& a : g.attributes(d).all()) {
        if (skipped.count(a.name()) != 0) continue;
        // The width (width, else pscale) is USD's widths, read back as width.
        if (a.name() == "width" || a.name() == "pscale") {
          EXPECT_TRUE(back.attributes(d).contains("width") || back.points.contains("width"))
              << what << " via .usda: no width";
          continue;
        }
        // USD's "vertex" interpolation is per point: with a point per vertex, a vertex
        // attribute reads back as a point attribute.
        const Attribute* b = back.attributes(d).find(a.name());
        if (b == nullptr && d == AttrDomain::Vertex) b = back.points.find(a.name());
        if (b == nullptr) {
          ADD_FAILURE() << what << " via .usda: attribute '" << a.name()
                        << "' neither written nor warned about";
          continue;
        }
        const Attribute expected = per_vertex(g, a, d);
        EXPECT_TRUE(same_values(expected, *b)) << what << " via .usda: attribute '" << a.name()
                                               << "' differs: " << first_difference(expected, *b);
      }
    }
    // Written again from what it read, it reads back the same.
    const Geometry again =
        UsdLayer(as_bytes(encode_usda(back, UsdOptions{}, "rt.usda")), "rt.usda").geometry();
    test::expect_same_geometry(back, again, what + " via .usda twice");
  }

  // .obj holds positions and topology only.
  if (const auto obj = encoded(what, ".obj", [&] { return as_bytes(encode_obj(g, "rt.obj")); })) {
    const Geometry back = read_obj_bytes(*obj, "rt.obj");
    expect_same_shape(g, back, false, what + " via .obj");
    EXPECT_EQ(as_bytes(encode_obj(back, "rt.obj")), *obj) << what;
  }
}

TEST(RoundTrip, EveryDataFileThroughEveryWriterWithAReader) {
  const std::vector<fs::path> files = readable_files();
  ASSERT_GE(files.size(), 40u) << "data/ holds fewer readable files than expected";
  int read = 0;
  for (const fs::path& file : files) {
    SCOPED_TRACE(file.string());
    Geometry g;
    try {
      g = read_geometry(file);
    } catch (const IoError&) {
      continue;  // a construct the readers refuse by name (Houdini volumes, ...)
    }
    ++read;
    round_trip(g, file.filename().string());
  }
  EXPECT_GE(read, 40) << "of " << files.size();
}

TEST(RoundTrip, MutatedFilesThatAReaderAcceptsThroughEveryWriterWithAReader) {
  int accepted = 0;
  int tried = 0;
  std::mt19937 rng(20261225);
  for (const fs::path& file : readable_files()) {
    if (fs::file_size(file) > kMutateBelow) continue;
    Bytes bytes = read_file_bytes(file);
    fs::path name = file.filename();
    // A .bgeo.sc is mutated inside its compression (a flipped compressed byte is only a corrupt
    // block): the payload is read as the .bgeo it is.
    if (format_suffix(file) == ".bgeo.sc") {
      bytes = scf::decompress(bytes);
      name = name.stem();  // "x.bgeo"
    }
    for (int k = 0; k < kMutationsPerFile; ++k) {
      const Bytes mutated = mutate(bytes, rng);
      ++tried;
      Geometry g;
      try {
        g = read_geometry_bytes(mutated, name);
      } catch (const IoError&) {
        continue;  // refused: the corrupt-input tests check how
      }
      ++accepted;
      round_trip(g, name.string() + " mutation " + std::to_string(k));
      if (HasFailure()) return;
    }
  }
  // Enough of them are read for the test to mean something.
  EXPECT_GE(accepted, tried / 5) << accepted << " of " << tried << " mutations read";
  std::printf("round trip: %d of %d mutated files read and round-tripped\n", accepted, tried);
}

}  // namespace
}  // namespace hair::io
