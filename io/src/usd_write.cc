// USD ASCII writer: Geometry -> UsdGeomBasisCurves, as a static layer or a time-sampled sequence.
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <utility>

#include "hair/io/file_util.h"
#include "hair/io/usd.h"
#include "usd_common.h"

namespace hair::io {
namespace fs = std::filesystem;
namespace {

constexpr const char* kIndent = "        ";

void append_number(std::string& out, float value) {
  char buffer[32];
  const auto r = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, r.ptr);
}

void append_number(std::string& out, double value) {
  char buffer[40];
  const auto r = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, r.ptr);
}

template <class T>
requires std::is_integral_v<T>
void append_number(std::string& out, T value) {
  char buffer[24];
  const auto r = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, r.ptr);
}

void append_quoted(std::string& out, const std::string& s) {
  out += '"';
  for (const char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        out += c;
    }
  }
  out += '"';
}

/// One authored property: its declaration, optional metadata and value text.
struct Property {
  std::string declaration;  // e.g. "point3f[] points"
  std::string metadata;     // e.g. "interpolation = \"vertex\"", or empty
  std::string value;
  /// Always time-sampled in a sequence (positions and their derivatives).
  bool animated = false;
  /// Part of the topology: must be the same in every frame.
  bool topology = false;
};

/// Elements of one USD array in USD's order: the curve vertices (through `index`) or primitives.
struct Elements {
  std::int64_t count = 0;
  const std::vector<int>* index = nullptr;  // element e reads value index[e] (null: e itself)
  std::int64_t at(std::int64_t e) const { return index != nullptr ? (*index)[e] : e; }
};

/// Writes the values of a plain attribute as a USD array: each element's components in
/// parenthesised groups of `group` (1: bare scalars, as elementSize arrays are written).
template <class T>
void append_array(std::string& out, const Attribute& a, const Elements& elements, int group,
                  bool quaternion, double scale) {
  const auto values = a.values<T>();
  const int n = a.tuple_size();
  out.reserve(out.size() + static_cast<std::size_t>(elements.count) * n * 12);
  out += '[';
  for (std::int64_t e = 0; e < elements.count; ++e) {
    const T* v = values.data() + elements.at(e) * n;
    for (int c = 0; c < n; ++c) {
      if (e > 0 || c > 0) out += (group > 1 && c % group != 0) ? ", " : (group > 1 ? ", (" : ", ");
      if (group > 1 && e == 0 && c == 0) out += '(';
      if constexpr (std::is_same_v<T, std::string>) {
        append_quoted(out, v[c]);
      } else if constexpr (std::is_floating_point_v<T>) {
        // Houdini quaternions are (i, j, k, real); USD writes (real, i, j, k).
        const T x = quaternion ? v[c - c % 4 + (c % 4 + 3) % 4] : v[c];
        append_number(out, scale == 1.0 ? x : static_cast<T>(static_cast<double>(x) * scale));
      } else {
        append_number(out, v[c]);
      }
      if (group > 1 && c % group == group - 1) out += ')';
    }
  }
  out += ']';
}

/// Value text of `a` over `elements` (numbers scaled by `scale`, for pscale -> widths).
std::string array_text(const Attribute& a, const Elements& elements, bool quaternion,
                       double scale = 1.0, int group = -1) {
  if (group < 0) group = a.tuple_size();
  std::string out;
  switch (a.type()) {
    case AttrType::Float32:
      append_array<float>(out, a, elements, group, quaternion, scale);
      break;
    case AttrType::Float64:
      append_array<double>(out, a, elements, group, quaternion, scale);
      break;
    case AttrType::Int32:
      append_array<std::int32_t>(out, a, elements, group, false, 1.0);
      break;
    case AttrType::Int64:
      append_array<std::int64_t>(out, a, elements, group, false, 1.0);
      break;
    case AttrType::String:
      append_array<std::string>(out, a, elements, group, false, 1.0);
      break;
  }
  return out;
}

/// A plain attribute holding `a`'s arrays padded to the longest (at least 1 tuple), with the
/// per-element tuple counts in `r_count`.
Attribute padded_array(const Attribute& a, Attribute& r_count) {
  const auto offsets = a.array_offsets();
  const int n = a.tuple_size();
  std::int64_t longest = 1;
  for (std::int64_t e = 0; e < a.size(); ++e)
    longest = std::max(longest, (offsets[e + 1] - offsets[e]) / n);
  const int width = static_cast<int>(longest) * n;
  Attribute out(a.name(), a.type(), width, false, a.size());
  const auto fill = [&]<class T>(T pad) {
    const auto values = a.values<T>();
    std::vector<T> flat(static_cast<std::size_t>(a.size()) * width, pad);
    auto counts = r_count.values_for_write<std::int32_t>();
    for (std::int64_t e = 0; e < a.size(); ++e) {
      std::copy(values.begin() + offsets[e], values.begin() + offsets[e + 1],
                flat.begin() + e * width);
      counts[e] = static_cast<std::int32_t>((offsets[e + 1] - offsets[e]) / n);
    }
    out.set_values(std::move(flat));
  };
  usd_detail::dispatch_type(a.type(), [&]<class T>(T) {
    if constexpr (std::is_floating_point_v<T>) {
      fill(std::numeric_limits<T>::quiet_NaN());
    } else if constexpr (std::is_integral_v<T>) {
      fill(T{-1});
    } else {
      fill(T());
    }
  });
  return out;
}

/// The USD value type of an attribute (without "[]"), and whether its tuple needs elementSize.
struct UsdType {
  std::string name;
  bool element_size = false;
  bool quaternion = false;
};

UsdType usd_type_of(const Attribute& a) {
  const int n = a.tuple_size();
  const std::string& q = a.qualifier();
  switch (a.type()) {
    case AttrType::Float32:
    case AttrType::Float64: {
      const bool d = a.type() == AttrType::Float64;
      const std::string s = d ? "d" : "f";
      const std::string scalar = d ? "double" : "float";
      if (n == 1) return {scalar};
      if (n == 2) return {q == "texturecoord" ? "texCoord2" + s : scalar + "2"};
      if (n == 3) {
        if (q == "point" || q == "hpoint") return {"point3" + s};
        if (q == "vector") return {"vector3" + s};
        if (q == "normal") return {"normal3" + s};
        if (q == "color") return {"color3" + s};
        if (q == "texturecoord") return {"texCoord3" + s};
        return {scalar + "3"};
      }
      if (n == 4) {
        if (q == "quaternion") return {"quat" + s, false, true};
        if (q == "color") return {"color4" + s};
        return {scalar + "4"};
      }
      return {scalar, true};
    }
    case AttrType::Int32:
      if (n == 1) return {"int"};
      if (n <= 4) return {"int" + std::to_string(n)};
      return {"int", true};
    case AttrType::Int64:
      return {"int64", n > 1};
    case AttrType::String:
      return {"string", n > 1};
  }
  return {};
}

std::string interpolation_of(AttrDomain domain) {
  switch (domain) {
    case AttrDomain::Point:
    case AttrDomain::Vertex:
      return "vertex";
    case AttrDomain::Primitive:
      return "uniform";
    case AttrDomain::Detail:
      return "constant";
  }
  return "constant";
}

bool is_identifier(const std::string& name) {
  if (name.empty() || std::isdigit(static_cast<unsigned char>(name[0]))) return false;
  return std::all_of(name.begin(), name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
  });
}

/// The USD properties `a` (on domain `d`) is written as: its primvar (or the schema property of
/// a well-known name) and, for an array attribute, the primvar of its element counts.
std::vector<std::string> usd_property_names(const Attribute& a, AttrDomain d) {
  const std::string& name = a.name();
  if (a.is_array()) return {"primvars:" + name, "primvars:" + name + "_count"};
  const bool per_point = d == AttrDomain::Point || d == AttrDomain::Vertex;
  const bool vec3 = a.is_numeric() && a.tuple_size() == 3;
  if ((name == "v" || name == "accel") && vec3 && per_point)
    return {name == "v" ? "velocities" : "accelerations"};
  if (name == "N" && vec3) return {"normals"};
  if (name == "Cd" && vec3 && a.type() == AttrType::Float32) return {"primvars:displayColor"};
  if (name == "Alpha" && a.type() == AttrType::Float32 && a.tuple_size() == 1)
    return {"primvars:displayOpacity"};
  if (name == "uv" && a.is_numeric() && (a.tuple_size() == 2 || a.tuple_size() == 3) &&
      a.type() != AttrType::Int32 && a.type() != AttrType::Int64)
    return {"primvars:st"};
  return {"primvars:" + name};
}

/// The properties of the curves prim for one frame.
std::vector<Property> curve_properties(const Geometry& g, const UsdOptions& options,
                                       const fs::path& path, Warnings* r_warnings) {
  const auto warn = [&](const std::string& w) {
    if (r_warnings != nullptr) r_warnings->push_back(path.string() + ": " + w);
  };
  validate_geometry(g, path);
  warn_index_pairs_not_written(g, path, r_warnings);
  const int curves = g.prims_num();
  std::string counts = "[";
  for (int c = 0; c < curves; ++c) {
    if (g.prim_closed[c]) {
      throw IoError(path, "primitive " + std::to_string(c) +
                              " is a closed polygon; USD output holds open curves only (write "
                              "meshes to .obj or .bgeo)");
    }
    const int n = g.prim_offsets[c + 1] - g.prim_offsets[c];
    if (n < 2) {
      throw IoError(path, "curve " + std::to_string(c) + " has " + std::to_string(n) +
                              " vertex; USD linear curves need at least 2");
    }
    if (c > 0) counts += ", ";
    append_number(counts, n);
  }
  counts += ']';

  // USD curves hold a point per vertex: a point no curve uses has no place (said, not dropped
  // silently), and a point that several vertices share is written once for each.
  if (!g.has_identity_topology()) {
    std::vector<char> used(g.points_num(), 0);
    for (const int p : g.vertex_points) used[p] = 1;
    if (const auto unused = std::count(used.begin(), used.end(), 0); unused > 0) {
      warn(std::to_string(unused) + " of " + std::to_string(g.points_num()) +
           " points belong to no curve; USD curves cannot hold them, not written");
    }
  }
  const Elements vertex_points{g.vertices_num(),
                               g.has_identity_topology() ? nullptr : &g.vertex_points};
  const Elements vertices{g.vertices_num(), nullptr};
  const Elements prims{curves, nullptr};
  const Elements detail{1, nullptr};
  const auto elements_of = [&](AttrDomain d) -> const Elements& {
    switch (d) {
      case AttrDomain::Point:
        return vertex_points;
      case AttrDomain::Vertex:
        return vertices;
      case AttrDomain::Primitive:
        return prims;
      case AttrDomain::Detail:
        return detail;
    }
    return detail;
  };

  std::vector<Property> props;
  props.push_back({"uniform token type", "", "\"linear\"", false, true});
  props.push_back({"uniform token wrap", "", "\"nonperiodic\"", false, true});
  props.push_back({"int[] curveVertexCounts", "", counts, false, true});

  const std::vector<Vec3f> positions = positions_of(g, path);
  {
    Attribute p("P", AttrType::Float32, 3, false, g.points_num());
    std::vector<float> flat(3 * positions.size());
    // memcpy of no bytes still needs valid pointers, which empty vectors need not have.
    if (!flat.empty()) std::memcpy(flat.data(), positions.data(), flat.size() * sizeof(float));
    p.set_values(std::move(flat));
    props.push_back({"point3f[] points", "", array_text(p, vertex_points, false), true, false});
  }

  // Widths and the extent they pad.
  const Attribute* width = nullptr;
  AttrDomain width_domain = AttrDomain::Point;
  double width_scale = 1.0;
  for (const char* name : {"width", "pscale"}) {
    for (const AttrDomain d :
         {AttrDomain::Point, AttrDomain::Vertex, AttrDomain::Primitive, AttrDomain::Detail}) {
      const Attribute* a = g.attributes(d).find(name);
      if (width == nullptr && a != nullptr && a->is_numeric() && !a->is_array() &&
          a->tuple_size() == 1) {
        width = a;
        width_domain = d;
        width_scale = std::strcmp(name, "pscale") == 0 ? 2.0 : 1.0;
      }
    }
  }
  double max_width = 0.0;
  if (width != nullptr) {
    const Elements& e = elements_of(width_domain);
    for (std::int64_t i = 0; i < e.count; ++i) {
      const double w = width->type() == AttrType::Float32   ? width->values<float>()[e.at(i)]
                       : width->type() == AttrType::Float64 ? width->values<double>()[e.at(i)]
                       : width->type() == AttrType::Int32
                           ? width->values<std::int32_t>()[e.at(i)]
                           : double(width->values<std::int64_t>()[e.at(i)]);
      max_width = std::max(max_width, std::abs(w * width_scale));
    }
    const std::string type = width->type() == AttrType::Float64 ? "double[]" : "float[]";
    if (width->type() == AttrType::Float32 || width->type() == AttrType::Float64) {
      props.push_back({"float[] widths",
                       "interpolation = \"" + interpolation_of(width_domain) + "\"",
                       array_text(*width, e, false, width_scale), false, false});
    } else {
      Attribute f(width->name(), AttrType::Float32, 1, false, width->size());
      std::vector<float> values(width->size());
      for (std::int64_t i = 0; i < width->size(); ++i) {
        values[i] = width->type() == AttrType::Int32 ? float(width->values<std::int32_t>()[i])
                                                     : float(width->values<std::int64_t>()[i]);
      }
      f.set_values(std::move(values));
      props.push_back({"float[] widths",
                       "interpolation = \"" + interpolation_of(width_domain) + "\"",
                       array_text(f, e, false, width_scale), false, false});
    }
  } else {
    const double w = options.width > 0.0 ? options.width : 1e-4 / options.meters_per_unit;
    max_width = w;
    std::string value = "[";
    append_number(value, static_cast<float>(w));
    value += ']';
    props.push_back({"float[] widths", "interpolation = \"constant\"", value, false, false});
  }

  // Extent: the points' bounds padded by half the largest width (as UsdGeomCurves computes it).
  {
    Vec3f lo = Vec3f::Constant(std::numeric_limits<float>::infinity());
    Vec3f hi = -lo;
    for (const Vec3f& p : positions) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    if (positions.empty()) lo = hi = Vec3f::Zero();
    const float pad = static_cast<float>(max_width * 0.5);
    std::string value = "[(";
    for (int c = 0; c < 3; ++c) {
      if (c > 0) value += ", ";
      append_number(value, lo[c] - pad);
    }
    value += "), (";
    for (int c = 0; c < 3; ++c) {
      if (c > 0) value += ", ";
      append_number(value, hi[c] + pad);
    }
    value += ")]";
    props.push_back({"float3[] extent", "", value, true, false});
  }

  // Every other attribute: schema properties for the well-known names, primvars for the rest.
  // A prim holds one property per name: where attributes of two domains would take the same
  // one (a point and a primitive "id", a point and a detail "Cd"), the finer domain's is
  // written and the other is said not to be.
  const auto writes = [&](const Attribute& a, AttrDomain d) {
    return !(a.name() == "P" && d == AttrDomain::Point) && &a != width && is_identifier(a.name());
  };
  std::map<std::string, std::pair<AttrDomain, const Attribute*>> owner;
  for (const AttrDomain d :
       {AttrDomain::Point, AttrDomain::Vertex, AttrDomain::Primitive, AttrDomain::Detail}) {
    for (const Attribute& a : g.attributes(d).all()) {
      if (!writes(a, d)) continue;
      for (std::string n : usd_property_names(a, d)) owner.try_emplace(std::move(n), d, &a);
    }
  }
  for (const AttrDomain d :
       {AttrDomain::Detail, AttrDomain::Primitive, AttrDomain::Point, AttrDomain::Vertex}) {
    for (const Attribute& a : g.attributes(d).all()) {
      const std::string& name = a.name();
      if (name == "P" && d == AttrDomain::Point) continue;
      if (&a == width) continue;
      if (!is_identifier(name)) {
        warn(std::string(domain_name(d)) + " attribute '" + name +
             "' is not a USD identifier; not written");
        continue;
      }
      const std::vector<std::string> names = usd_property_names(a, d);
      const auto taken = std::find_if(names.begin(), names.end(), [&](const std::string& n) {
        return owner.at(n).second != &a;
      });
      if (taken != names.end()) {
        const auto& [other_domain, other] = owner.at(*taken);
        warn(std::string(domain_name(d)) + " attribute '" + name + "' would be USD property '" +
             *taken + "' like " + std::string(domain_name(other_domain)) + " attribute '" +
             other->name() + "'; a prim holds one, not written");
        continue;
      }
      const Elements& e = elements_of(d);
      if (a.is_array()) {
        // USD primvars hold fixed-size elements: pad each array to the longest (-1 / NaN / "")
        // and add <name>_count; the reader turns the pair back into an array attribute.
        Attribute count(name + "_count", AttrType::Int32, 1, false, a.size());
        const Attribute padded = padded_array(a, count);
        Attribute one_tuple(name, a.type(), a.tuple_size(), false, 0);
        one_tuple.set_qualifier(a.qualifier());
        const UsdType type = usd_type_of(one_tuple);
        const int group = type.element_size ? 1 : a.tuple_size();
        const int element_size = padded.tuple_size() / (type.element_size ? 1 : a.tuple_size());
        const std::string interpolation = "interpolation = \"" + interpolation_of(d) + "\"";
        props.push_back({type.name + "[] primvars:" + name,
                         interpolation + "\n" + std::string(kIndent) +
                             "    elementSize = " + std::to_string(element_size),
                         array_text(padded, e, type.quaternion, 1.0, group), false, false});
        props.push_back({"int[] primvars:" + name + "_count", interpolation,
                         array_text(count, e, false), false, false});
        continue;
      }
      if (names.front() == "velocities" || names.front() == "accelerations") {
        props.push_back({"vector3f[] " + names.front(), "", array_text(a, e, false), true, false});
        continue;
      }
      UsdType type = usd_type_of(a);
      const std::string& usd_name = names.front();
      if (usd_name == "normals") {
        type.name = a.type() == AttrType::Float64 ? "normal3d" : "normal3f";
      } else if (usd_name == "primvars:displayColor") {
        type.name = "color3f";
      } else if (usd_name == "primvars:st") {
        type.name = std::string("texCoord") + (a.tuple_size() == 2 ? "2" : "3") +
                    (a.type() == AttrType::Float64 ? "d" : "f");
      }
      std::string metadata = "interpolation = \"" + interpolation_of(d) + "\"";
      if (type.element_size)
        metadata +=
            "\n" + std::string(kIndent) + "    elementSize = " + std::to_string(a.tuple_size());
      props.push_back(
          {type.name + "[] " + usd_name, metadata,
           array_text(a, e, type.quaternion, 1.0, type.element_size ? 1 : a.tuple_size()), false,
           false});
    }
  }
  for (const Group& group : g.groups) {
    warn(std::string(domain_name(group.domain)) + " group '" + group.name +
         "' is not written to USD");
  }
  return props;
}

std::string header_text(const UsdOptions& options, std::optional<std::pair<double, double>> range) {
  using usd_detail::append_metadata_line;
  std::string out =
      "#usda 1.0\n(\n    defaultPrim = \"hair\"\n    doc = \"Written by hairdeform " HAIR_VERSION
      "\"\n";
  if (range) append_metadata_line(out, "endTimeCode", range->second);
  append_metadata_line(out, "framesPerSecond", options.fps);
  append_metadata_line(out, "metersPerUnit", options.meters_per_unit);
  if (range) append_metadata_line(out, "startTimeCode", range->first);
  append_metadata_line(out, "timeCodesPerSecond", options.fps);
  out += "    upAxis = \"" + options.up_axis + "\"\n)\n\n";
  out +=
      "def Xform \"hair\" (\n    kind = \"component\"\n)\n{\n    def BasisCurves \"curves\"\n    "
      "{\n";
  return out;
}

constexpr const char* kFooter = "    }\n}\n";

void append_metadata(std::string& out, const std::string& metadata) {
  if (metadata.empty()) return;
  out += " (\n";
  out += kIndent;
  out += "    ";
  out += metadata;
  out += "\n";
  out += kIndent;
  out += ")";
}

void check_options(const UsdOptions& options, const fs::path& path) {
  if (options.up_axis != "Y" && options.up_axis != "Z") {
    throw IoError(path, "upAxis must be Y or Z, not '" + options.up_axis + "'");
  }
  if (!(options.meters_per_unit > 0.0) || !(options.fps > 0.0) || !(options.width >= 0.0)) {
    throw IoError(path, "metersPerUnit and fps must be positive and the width not negative");
  }
}

}  // namespace

std::string encode_usda(const Geometry& geometry, const UsdOptions& options, const fs::path& path,
                        Warnings* r_warnings) {
  check_options(options, path);
  const std::vector<Property> props = curve_properties(geometry, options, path, r_warnings);
  std::string out = header_text(options, std::nullopt);
  for (const Property& p : props) {
    out += kIndent;
    out += p.declaration;
    out += " = ";
    out += p.value;
    append_metadata(out, p.metadata);
    out += '\n';
  }
  out += kFooter;
  return out;
}

void write_usda(const fs::path& path, const Geometry& geometry, const UsdOptions& options,
                Warnings* r_warnings) {
  write_file_atomic(path, encode_usda(geometry, options, path, r_warnings));
}

// ---------------------------------------------------------------------------------------------
// Sequences

struct UsdSequenceWriter::State {
  fs::path path;
  UsdOptions options;
  struct Track {
    Property first;
    /// Whether the property has time samples (streamed to `file`).
    bool sampled = false;
    fs::path temporary;
    std::FILE* file = nullptr;
  };
  std::vector<Track> tracks;
  std::vector<double> times;
  bool finished = false;

  void write_sample(Track& t, double time, const std::string& value) {
    std::string line = kIndent;
    line += "    ";
    append_number(line, time);
    line += ": ";
    if (std::fwrite(line.data(), 1, line.size(), t.file) != line.size() ||
        std::fwrite(value.data(), 1, value.size(), t.file) != value.size() ||
        std::fputs(",\n", t.file) < 0) {
      throw IoError(
          path, std::string("cannot write the temporary time samples: ") + std::strerror(errno));
    }
  }

  void start_samples(Track& t, std::size_t index) {
    t.temporary = path;
    t.temporary += ".samples" + std::to_string(index) + ".tmp";
    t.file = std::fopen(t.temporary.c_str(), "wb");
    if (t.file == nullptr) {
      throw IoError(path, "cannot create " + t.temporary.string() + ": " + std::strerror(errno));
    }
    t.sampled = true;
  }

  void close_all() {
    for (Track& t : tracks) {
      if (t.file != nullptr) std::fclose(t.file);
      t.file = nullptr;
      if (!t.temporary.empty()) {
        std::error_code ec;
        fs::remove(t.temporary, ec);
      }
    }
  }
};

UsdSequenceWriter::UsdSequenceWriter(fs::path path, UsdOptions options)
    : state_(std::make_unique<State>()) {
  check_options(options, path);
  state_->path = std::move(path);
  state_->options = std::move(options);
  std::error_code ec;
  if (state_->path.has_parent_path()) fs::create_directories(state_->path.parent_path(), ec);
}

UsdSequenceWriter::~UsdSequenceWriter() { state_->close_all(); }

const fs::path& UsdSequenceWriter::path() const { return state_->path; }

void UsdSequenceWriter::add_frame(const Geometry& geometry, double time_code,
                                  Warnings* r_warnings) {
  State& s = *state_;
  HAIR_CHECK(!s.finished);
  if (!s.times.empty() && !(time_code > s.times.back())) {
    throw IoError(s.path, "time codes must increase (" + std::to_string(time_code) + " after " +
                              std::to_string(s.times.back()) + ")");
  }
  std::vector<Property> props = curve_properties(geometry, s.options, s.path, r_warnings);
  const std::string at = "time code " + usd_detail::number_text(time_code) + ": ";
  if (s.times.empty()) {
    for (std::size_t i = 0; i < props.size(); ++i) {
      State::Track& t = s.tracks.emplace_back();
      t.first = std::move(props[i]);
      if (t.first.animated) {
        s.start_samples(t, i);
        s.write_sample(t, time_code, t.first.value);
        t.first.value.clear();
      }
    }
    s.times.push_back(time_code);
    return;
  }
  for (std::size_t i = 0; i < std::max(props.size(), s.tracks.size()); ++i) {
    if (i >= props.size() || i >= s.tracks.size() ||
        props[i].declaration != s.tracks[i].first.declaration ||
        props[i].metadata != s.tracks[i].first.metadata) {
      const std::string name =
          i < props.size() ? props[i].declaration : s.tracks[i].first.declaration;
      throw IoError(s.path, at + "'" + name +
                                "' differs from the first frame's properties; every frame must "
                                "have the same attributes");
    }
  }
  for (std::size_t i = 0; i < props.size(); ++i) {
    State::Track& t = s.tracks[i];
    Property& p = props[i];
    if (t.first.topology) {
      if (p.value != t.first.value) {
        throw IoError(s.path, at + "the curve topology (" + p.declaration +
                                  ") differs from the first frame's");
      }
      continue;
    }
    if (!t.sampled && p.value != t.first.value) {
      // Changed for the first time: the earlier frames all held the first value.
      s.start_samples(t, i);
      for (const double earlier : s.times) s.write_sample(t, earlier, t.first.value);
    }
    if (t.sampled) s.write_sample(t, time_code, p.value);
  }
  s.times.push_back(time_code);
}

void UsdSequenceWriter::finish() {
  State& s = *state_;
  HAIR_CHECK(!s.finished);
  if (s.times.empty()) throw IoError(s.path, "no frames to write");
  for (State::Track& t : s.tracks) {
    if (t.file != nullptr && std::fflush(t.file) != 0) {
      throw IoError(
          s.path, std::string("cannot write the temporary time samples: ") + std::strerror(errno));
    }
  }
  write_via_temporary(s.path, [&](const fs::path& tmp) {
    std::FILE* out = std::fopen(tmp.c_str(), "wb");
    if (out == nullptr) throw IoError(s.path, std::string("cannot write: ") + std::strerror(errno));
    bool ok = true;
    const auto put = [&](const std::string& text) {
      ok = ok && std::fwrite(text.data(), 1, text.size(), out) == text.size();
    };
    put(header_text(s.options, std::make_pair(s.times.front(), s.times.back())));
    std::vector<char> buffer(1 << 20);
    for (State::Track& t : s.tracks) {
      std::string line = kIndent + t.first.declaration;
      if (!t.sampled) {
        line += " = " + t.first.value;
        append_metadata(line, t.first.metadata);
        put(line + "\n");
        continue;
      }
      if (!t.first.metadata.empty()) {
        append_metadata(line, t.first.metadata);
        put(line + "\n");
        line = kIndent + t.first.declaration;
      }
      put(line + ".timeSamples = {\n");
      std::FILE* in = std::fopen(t.temporary.c_str(), "rb");
      if (in == nullptr) ok = false;
      while (ok && in != nullptr) {
        const std::size_t n = std::fread(buffer.data(), 1, buffer.size(), in);
        if (n == 0) break;
        ok = std::fwrite(buffer.data(), 1, n, out) == n;
      }
      if (in != nullptr) std::fclose(in);
      put(std::string(kIndent) + "}\n");
    }
    put(kFooter);
    const bool closed = std::fclose(out) == 0;
    if (!ok || !closed) throw IoError(s.path, std::string("write failed: ") + std::strerror(errno));
  });
  s.finished = true;
  s.close_all();
}

}  // namespace hair::io
