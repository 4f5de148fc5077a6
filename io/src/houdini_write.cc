// Writing Geometry as Houdini .geo / .bgeo / .bgeo.sc. ASCII uses long names and tuples;
// binary follows what Houdini 18.5 writes: compact primitive run names, paged values with
// constant-page flags, strings as tokens.
#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <unordered_map>

#include "hair/io/file_util.h"
#include "hair/io/houdini.h"
#include "hjson.h"
#include "scf.h"
#include "write_buffers.h"

namespace hair::io {
namespace {

constexpr std::int64_t kPageSize = 1024;
constexpr const char* kFileVersion = "18.5.506";

std::string_view storage_name(AttrType type) {
  switch (type) {
    case AttrType::Float32:
      return "fpreal32";
    case AttrType::Float64:
      return "fpreal64";
    case AttrType::Int32:
      return "int32";
    case AttrType::Int64:
      return "int64";
    case AttrType::String:
      return "int32";
  }
  return "fpreal32";
}

/// Distinct strings in first-use order and, per value, its index in that list.
struct StringTable {
  explicit StringTable(std::span<const std::string> values) : indices(values.size()) {
    std::unordered_map<std::string, std::int32_t> lookup;
    for (std::size_t i = 0; i < values.size(); ++i) {
      const auto [it, inserted] =
          lookup.emplace(values[i], static_cast<std::int32_t>(strings.size()));
      if (inserted) strings.push_back(values[i]);
      indices[i] = it->second;
    }
  }
  std::vector<std::string> strings;
  std::vector<std::int32_t> indices;
};

class Writer {
 public:
  Writer(hjson::Emitter& out, bool binary) : out_(out), binary_(binary) {}

  void write(const Geometry& g);

 private:
  void pair_key(std::string_view k) { out_.string(k); }

  template <class T>
  void scalar(T v) {
    if constexpr (std::is_same_v<T, float>)
      out_.real32(v);
    else if constexpr (std::is_same_v<T, double>)
      out_.real64(v);
    else
      out_.integer(v);
  }

  /// A values block for `n` elements of `k` components of type T.
  template <class T>
  void values_block(std::span<const T> values, std::int64_t n, int k, std::string_view storage);
  void attribute(const Attribute& a);
  void attribute_list(std::string_view key, const AttributeSet& set, const Geometry& g,
                      AttrDomain domain);
  void index_pair(const IndexPairAttribute& a);
  void primitives(const Geometry& g);
  void groups(std::string_view key, const Geometry& g, AttrDomain domain);

  hjson::Emitter& out_;
  bool binary_;
};

template <class T>
void Writer::values_block(std::span<const T> values, std::int64_t n, int k,
                          std::string_view storage) {
  out_.begin_array();
  pair_key("size");
  out_.integer(k);
  pair_key("storage");
  out_.string(storage);
  if (!binary_) {
    pair_key("tuples");
    out_.begin_array();
    for (std::int64_t e = 0; e < n; ++e) {
      out_.uniform(values.subspan(e * k, k));
    }
    out_.end_array();
    out_.end_array();
    return;
  }
  // Paged storage: per page either every tuple or, when all are equal, one tuple.
  const std::int64_t pages = (n + kPageSize - 1) / kPageSize;
  std::vector<std::uint8_t> constant(pages, 0);
  bool any_constant = false;
  for (std::int64_t p = 0; p < pages; ++p) {
    const std::int64_t e0 = p * kPageSize;
    const std::int64_t m = std::min(kPageSize, n - e0);
    bool same = m > 1;
    for (std::int64_t e = 1; same && e < m; ++e) {
      same = std::memcmp(&values[(e0 + e) * k], &values[e0 * k], sizeof(T) * k) == 0;
    }
    constant[p] = same ? 1 : 0;
    any_constant = any_constant || same;
  }
  // Only pages of equal tuples are shortened; otherwise the values are the page data as they are.
  std::vector<T> raw;
  if (any_constant) {
    raw.reserve(values.size());
    for (std::int64_t p = 0; p < pages; ++p) {
      const std::int64_t e0 = p * kPageSize;
      const std::int64_t m = constant[p] ? 1 : std::min(kPageSize, n - e0);
      raw.insert(raw.end(), values.begin() + e0 * k, values.begin() + (e0 + m) * k);
    }
  }
  pair_key("pagesize");
  out_.integer(kPageSize);
  if (any_constant) {
    pair_key("constantpageflags");
    out_.begin_array();
    out_.uniform_bools(constant);
    out_.end_array();
  }
  pair_key("rawpagedata");
  out_.uniform(any_constant ? std::span<const T>(raw)
                            : values.first(static_cast<std::size_t>(n * k)));
  out_.end_array();
}

void Writer::attribute(const Attribute& a) {
  out_.begin_array();
  // Definition.
  out_.begin_array();
  pair_key("scope");
  out_.string("public");
  pair_key("type");
  if (a.is_array()) {
    out_.string(a.type() == AttrType::String ? "stringarray" : "arraydata");
  } else {
    out_.string(a.type() == AttrType::String ? "string" : "numeric");
  }
  pair_key("name");
  out_.string(a.name());
  pair_key("options");
  out_.begin_map();
  if (!a.qualifier().empty()) {
    out_.key("type");
    out_.begin_map();
    out_.key("type");
    out_.string("string");
    out_.key("value");
    out_.string(a.qualifier());
    out_.end_map();
  }
  out_.end_map();
  out_.end_array();

  // Data.
  const std::int64_t n = a.size();
  const int k = a.tuple_size();
  out_.begin_array();
  if (a.is_array()) {
    pair_key("storage");
    out_.string(a.type() == AttrType::String ? "int32" : storage_name(a.type()));
    pair_key("size");
    out_.integer(k);
    const auto offsets = a.array_offsets();
    if (a.type() == AttrType::String) {
      const StringTable table(a.values<std::string>());
      pair_key("strings");
      out_.begin_array();
      for (const std::string& s : table.strings) out_.string(s);
      out_.end_array();
      pair_key("indices");
      out_.begin_array();
      for (std::int64_t e = 0; e < n; ++e) {
        out_.uniform(std::span<const std::int32_t>(table.indices)
                         .subspan(offsets[e], offsets[e + 1] - offsets[e]));
      }
      out_.end_array();
      out_.end_array();
      out_.end_array();
      return;
    }
    pair_key("values");
    out_.begin_array();
    const auto each = [&](auto values) {
      for (std::int64_t e = 0; e < n; ++e) {
        out_.uniform(values.subspan(offsets[e], offsets[e + 1] - offsets[e]));
      }
    };
    switch (a.type()) {
      case AttrType::Float32:
        each(a.values<float>());
        break;
      case AttrType::Float64:
        each(a.values<double>());
        break;
      case AttrType::Int32:
        each(a.values<std::int32_t>());
        break;
      case AttrType::Int64:
        each(a.values<std::int64_t>());
        break;
      case AttrType::String:
        break;
    }
    out_.end_array();
  } else if (a.type() == AttrType::String) {
    pair_key("size");
    out_.integer(k);
    pair_key("storage");
    out_.string("int32");
    const StringTable table(a.values<std::string>());
    pair_key("strings");
    out_.begin_array();
    for (const std::string& s : table.strings) out_.string(s);
    out_.end_array();
    pair_key("indices");
    values_block(std::span<const std::int32_t>(table.indices), n, k, "int32");
  } else {
    pair_key("size");
    out_.integer(k);
    pair_key("storage");
    out_.string(storage_name(a.type()));
    pair_key("defaults");
    out_.begin_array();
    const std::vector<double> defaults =
        a.defaults().empty() ? std::vector<double>{0.0} : a.defaults();
    pair_key("size");
    out_.integer(static_cast<std::int64_t>(defaults.size()));
    pair_key("storage");
    out_.string("fpreal64");
    pair_key("values");
    out_.uniform(std::span<const double>(defaults));
    out_.end_array();
    pair_key("values");
    switch (a.type()) {
      case AttrType::Float32:
        values_block(a.values<float>(), n, k, "fpreal32");
        break;
      case AttrType::Float64:
        values_block(a.values<double>(), n, k, "fpreal64");
        break;
      case AttrType::Int32:
        values_block(a.values<std::int32_t>(), n, k, "int32");
        break;
      case AttrType::Int64:
        values_block(a.values<std::int64_t>(), n, k, "int64");
        break;
      case AttrType::String:
        break;
    }
  }
  out_.end_array();
  out_.end_array();
}

void Writer::attribute_list(std::string_view key, const AttributeSet& set, const Geometry& g,
                            AttrDomain domain) {
  const bool pairs = std::any_of(g.index_pairs.begin(), g.index_pairs.end(),
                                 [&](const IndexPairAttribute& a) { return a.domain == domain; });
  if (set.empty() && !pairs) return;
  pair_key(key);
  out_.begin_array();
  for (const Attribute& a : set.all()) attribute(a);
  for (const IndexPairAttribute& a : g.index_pairs) {
    if (a.domain == domain) index_pair(a);
  }
  out_.end_array();
}

// The layout read_indexpair reads (houdini_read.cc): the indices as one block of `entries`
// components, the values as one block per entry, the object table component by component.
void Writer::index_pair(const IndexPairAttribute& a) {
  out_.begin_array();
  out_.begin_array();
  pair_key("scope");
  out_.string(a.scope);
  pair_key("type");
  out_.string("indexpair");
  pair_key("name");
  out_.string(a.name);
  pair_key("options");
  out_.begin_map();
  out_.key("type");
  out_.begin_map();
  out_.key("type");
  out_.string("string");
  out_.key("value");
  out_.string("indexpair");
  out_.end_map();
  out_.end_map();
  out_.end_array();

  const std::int64_t n = a.index.size();
  const auto single = [&](std::string_view key, std::string_view storage, auto value) {
    pair_key(key);
    out_.begin_array();
    pair_key("size");
    out_.integer(1);
    pair_key("storage");
    out_.string(storage);
    pair_key("values");
    out_.uniform(std::span<const decltype(value)>(&value, 1));
    out_.end_array();
  };
  out_.begin_array();
  single("idefault", "int64", a.index_default);
  single("vdefault", "fpreal64", a.value_default);
  pair_key("objectsets");
  out_.begin_array();
  out_.begin_array();
  pair_key("entries");
  out_.integer(a.objects);
  pair_key("properties");
  out_.begin_array();
  for (const IndexPairProperty& p : a.properties) {
    const Attribute& v = p.values;
    const int k = v.tuple_size();
    out_.begin_array();
    pair_key("name");
    out_.string(v.name());
    pair_key("storage");
    out_.string(v.type() == AttrType::String ? "string" : storage_name(v.type()));
    pair_key("size");
    out_.integer(k);
    pair_key("defaults");
    out_.begin_array();
    if (v.type() == AttrType::String) {
      for (const std::string& d : p.string_defaults) out_.string(d);
    } else {
      for (const double d : v.defaults()) scalar(d);
    }
    out_.end_array();
    pair_key("value");
    out_.begin_array();
    const auto columns = [&](auto values) {
      using T = typename decltype(values)::value_type;
      std::vector<std::remove_const_t<T>> column(static_cast<std::size_t>(a.objects));
      for (int c = 0; c < k; ++c) {
        for (std::int64_t o = 0; o < a.objects; ++o) column[o] = values[o * k + c];
        if constexpr (std::is_same_v<std::remove_const_t<T>, std::string>) {
          out_.begin_array();
          for (const std::string& x : column) out_.string(x);
          out_.end_array();
        } else {
          out_.uniform(std::span<const std::remove_const_t<T>>(column));
        }
      }
    };
    switch (v.type()) {
      case AttrType::Float32:
        columns(v.values<float>());
        break;
      case AttrType::Float64:
        columns(v.values<double>());
        break;
      case AttrType::Int32:
        columns(v.values<std::int32_t>());
        break;
      case AttrType::Int64:
        columns(v.values<std::int64_t>());
        break;
      case AttrType::String:
        columns(v.values<std::string>());
        break;
    }
    out_.end_array();
    out_.end_array();
  }
  out_.end_array();
  out_.end_array();
  out_.end_array();
  const bool wide_index = a.index.type() == AttrType::Int64;
  const bool wide_value = a.value.type() == AttrType::Float64;
  pair_key("istorage");
  out_.string(wide_index ? "int64" : "int32");
  pair_key("vsize");
  out_.integer(a.value_size);
  pair_key("vstorage");
  out_.string(wide_value ? "fpreal64" : "fpreal32");
  pair_key("entries");
  out_.integer(a.entries);
  pair_key("index");
  if (wide_index) {
    values_block(a.index.values<std::int64_t>(), n, a.entries, "int64");
  } else {
    values_block(a.index.values<std::int32_t>(), n, a.entries, "int32");
  }
  pair_key("value");
  out_.begin_array();
  const auto per_entry = [&](auto values, std::string_view storage) {
    using T = std::remove_const_t<typename decltype(values)::value_type>;
    std::vector<T> one(static_cast<std::size_t>(n) * a.value_size);
    for (int e = 0; e < a.entries; ++e) {
      for (std::int64_t i = 0; i < n; ++i) {
        for (int c = 0; c < a.value_size; ++c) {
          one[i * a.value_size + c] = values[(i * a.entries + e) * a.value_size + c];
        }
      }
      values_block(std::span<const T>(one), n, a.value_size, storage);
    }
  };
  if (wide_value) {
    per_entry(a.value.values<double>(), "fpreal64");
  } else {
    per_entry(a.value.values<float>(), "fpreal32");
  }
  out_.end_array();
  out_.end_array();
  out_.end_array();
}

void Writer::primitives(const Geometry& g) {
  out_.begin_array();
  int prim = 0;
  while (prim < g.prims_num()) {
    const bool closed = g.prim_closed[prim] != 0;
    int end = prim;
    while (end < g.prims_num() && (g.prim_closed[end] != 0) == closed) ++end;
    // Run-length encode the vertex counts.
    std::vector<std::int64_t> rle;
    for (int p = prim; p < end; ++p) {
      const std::int64_t n = g.prim_offsets[p + 1] - g.prim_offsets[p];
      if (!rle.empty() && rle[rle.size() - 2] == n) {
        ++rle.back();
      } else {
        rle.push_back(n);
        rle.push_back(1);
      }
    }
    out_.begin_array();
    out_.begin_array();
    pair_key("type");
    if (binary_) {
      out_.string(closed ? "p_r" : "c_r");
    } else {
      out_.string(closed ? "Polygon_run" : "PolygonCurve_run");
    }
    out_.end_array();
    out_.begin_array();
    pair_key(binary_ ? "s_v" : "startvertex");
    out_.integer(g.prim_offsets[prim]);
    pair_key(binary_ ? "n_p" : "nprimitives");
    out_.integer(end - prim);
    pair_key(binary_ ? "r_v" : "nvertices_rle");
    out_.uniform(std::span<const std::int64_t>(rle));
    out_.end_array();
    out_.end_array();
    prim = end;
  }
  out_.end_array();
}

void Writer::groups(std::string_view key, const Geometry& g, AttrDomain domain) {
  bool any = false;
  for (const Group& group : g.groups) any = any || group.domain == domain;
  if (!any) return;
  pair_key(key);
  out_.begin_array();
  for (const Group& group : g.groups) {
    if (group.domain != domain) continue;
    out_.begin_array();
    out_.begin_array();
    pair_key("name");
    out_.string(group.name);
    out_.end_array();
    out_.begin_array();
    pair_key("selection");
    out_.begin_array();
    pair_key("unordered");
    out_.begin_array();
    pair_key("boolRLE");
    std::vector<std::int64_t> rle;
    for (std::size_t i = 0; i < group.members.size();) {
      std::size_t j = i;
      while (j < group.members.size() && group.members[j] == group.members[i]) ++j;
      rle.push_back(static_cast<std::int64_t>(j - i));
      rle.push_back(group.members[i] ? 1 : 0);
      i = j;
    }
    out_.begin_array();
    for (std::size_t i = 0; i < rle.size(); i += 2) {
      out_.integer(rle[i]);
      out_.boolean(rle[i + 1] != 0);
    }
    out_.end_array();
    out_.end_array();
    out_.end_array();
    out_.end_array();
    out_.end_array();
  }
  out_.end_array();
}

void Writer::write(const Geometry& g) {
  out_.begin_array();
  pair_key("fileversion");
  out_.string(kFileVersion);
  pair_key("hasindex");
  out_.boolean(false);
  pair_key("pointcount");
  out_.integer(g.points_num());
  pair_key("vertexcount");
  out_.integer(g.vertices_num());
  pair_key("primitivecount");
  out_.integer(g.prims_num());
  out_.newline();
  pair_key("info");
  out_.begin_map();
  out_.key("software");
  out_.string("hairdeform " HAIR_VERSION);
  out_.end_map();
  out_.newline();
  pair_key("topology");
  out_.begin_array();
  pair_key("pointref");
  out_.begin_array();
  pair_key("indices");
  out_.uniform(std::span<const std::int32_t>(
      reinterpret_cast<const std::int32_t*>(g.vertex_points.data()), g.vertex_points.size()));
  out_.end_array();
  out_.end_array();
  out_.newline();
  pair_key("attributes");
  out_.begin_array();
  attribute_list("vertexattributes", g.vertices, g, AttrDomain::Vertex);
  attribute_list("pointattributes", g.points, g, AttrDomain::Point);
  attribute_list("primitiveattributes", g.prims, g, AttrDomain::Primitive);
  attribute_list("globalattributes", g.detail, g, AttrDomain::Detail);
  out_.end_array();
  out_.newline();
  pair_key("primitives");
  primitives(g);
  groups("pointgroups", g, AttrDomain::Point);
  groups("vertexgroups", g, AttrDomain::Vertex);
  groups("primitivegroups", g, AttrDomain::Primitive);
  out_.end_array();
  out_.newline();
}

}  // namespace

namespace {

/// The binary encoding of `geometry` into `r_bytes` (emptied first).
void encode_binary(const Geometry& geometry, std::vector<std::uint8_t>& r_bytes) {
  r_bytes.clear();
  hjson::BinaryEmitter emitter(r_bytes);
  Writer(emitter, true).write(geometry);
}

}  // namespace

std::vector<std::uint8_t> encode_houdini(const Geometry& geometry, HoudiniEncoding encoding,
                                         const std::filesystem::path& path) {
  validate_geometry(geometry, path);
  if (encoding == HoudiniEncoding::Ascii) {
    std::string text;
    hjson::AsciiEmitter emitter(text);
    try {
      Writer(emitter, false).write(geometry);
    } catch (const std::domain_error&) {
      throw IoError(path, "ASCII .geo cannot hold NaN or infinite values; write .bgeo or .bgeo.sc");
    } catch (const hjson::NotUtf8& e) {
      throw IoError(path, "the name or string " + quote(e.text) +
                              " is not UTF-8 text, which ASCII .geo cannot hold; write .bgeo or "
                              ".bgeo.sc");
    }
    return {text.begin(), text.end()};
  }
  std::vector<std::uint8_t> bytes;
  encode_binary(geometry, bytes);
  if (encoding == HoudiniEncoding::BinaryCompressed) return scf::compress(bytes);
  return bytes;
}

void write_houdini(const std::filesystem::path& path, const Geometry& geometry,
                   HoudiniEncoding encoding) {
  if (encoding == HoudiniEncoding::Ascii) {
    write_file_atomic(path, encode_houdini(geometry, encoding, path));
    return;
  }
  // The same bytes as encode_houdini, in buffers kept from earlier writes.
  validate_geometry(geometry, path);
  PooledBytes payload;
  encode_binary(geometry, payload.emptied());
  if (encoding == HoudiniEncoding::Binary) {
    write_file_atomic(path, payload.bytes());
    return;
  }
  PooledBytes packed;
  scf::compress(payload.bytes(), packed.bytes());
  write_file_atomic(path, packed.bytes());
}

}  // namespace hair::io
