#include "info.h"

#include <algorithm>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "hair/io/file_util.h"
#include "hair/io/formats.h"
#include "hair/io/usd.h"

namespace hair::app {
namespace {

using nlohmann::ordered_json;

std::string format_name(const std::filesystem::path& path) {
  const std::string s = io::format_suffix(path);
  if (s == ".geo") return "Houdini ASCII geometry";
  if (s == ".bgeo") return "Houdini binary geometry";
  if (s == ".bgeo.sc") return "Houdini binary geometry, blosc compressed";
  if (s == ".obj") return "Wavefront OBJ";
  if (s == ".tfx") return "AMD TressFX hair";
  if (s == ".tfxmesh") return "AMD TressFX mesh";
  if (s == ".hair") return "cyHair";
  if (s == ".pc2") return "PC2 point cache";
  if (s == ".pc2.sc") return "PC2 point cache (blosc container)";
  if (s == ".usda") return "USD ASCII layer (BasisCurves)";
  return s;
}

ordered_json bounds_json(const Bounds3f& b) {
  if (b.empty()) return nullptr;
  return {{"min", {b.min.x(), b.min.y(), b.min.z()}}, {"max", {b.max.x(), b.max.y(), b.max.z()}}};
}

ordered_json describe_geometry(const io::Geometry& g, const std::filesystem::path& path) {
  ordered_json out;
  out["file"] = path.string();
  out["format"] = format_name(path);
  out["points"] = g.points_num();
  out["vertices"] = g.vertices_num();
  out["primitives"] = g.prims_num();
  int open = 0;
  int closed = 0;
  int min_n = std::numeric_limits<int>::max();
  int max_n = 0;
  for (int p = 0; p < g.prims_num(); ++p) {
    const int n = g.prim_offsets[p + 1] - g.prim_offsets[p];
    (g.prim_closed[p] ? closed : open)++;
    min_n = std::min(min_n, n);
    max_n = std::max(max_n, n);
  }
  out["open_curves"] = open;
  out["closed_polygons"] = closed;
  if (g.prims_num() > 0) {
    out["vertices_per_primitive"] = {
        {"min", min_n}, {"mean", double(g.vertices_num()) / g.prims_num()}, {"max", max_n}};
  }
  if (g.points.contains("P"))
    out["bounds"] = bounds_json(compute_bounds(io::positions_of(g, path)));
  ordered_json attrs = ordered_json::array();
  for (AttrDomain d :
       {AttrDomain::Point, AttrDomain::Vertex, AttrDomain::Primitive, AttrDomain::Detail}) {
    for (const Attribute& a : g.attributes(d).all()) {
      ordered_json j;
      j["domain"] = domain_name(d);
      j["name"] = a.name();
      j["type"] = type_name(a.type());
      j["size"] = a.tuple_size();
      j["array"] = a.is_array();
      j["qualifier"] = a.qualifier();
      attrs.push_back(j);
    }
    for (const io::IndexPairAttribute& a : g.index_pairs) {
      if (a.domain != d) continue;
      ordered_json j;
      j["domain"] = domain_name(d);
      j["name"] = a.name;
      j["type"] = "indexpair";
      j["size"] = a.entries;
      j["array"] = false;
      j["qualifier"] = std::to_string(a.objects) + " objects";
      attrs.push_back(j);
    }
  }
  out["attributes"] = attrs;
  ordered_json groups = ordered_json::array();
  for (const io::Group& grp : g.groups) {
    groups.push_back({{"domain", domain_name(grp.domain)},
                      {"name", grp.name},
                      {"members", std::count(grp.members.begin(), grp.members.end(), 1)}});
  }
  out["groups"] = groups;
  return out;
}

std::string to_text(const ordered_json& j) {
  std::ostringstream out;
  out << j["file"].get<std::string>() << "\n";
  out << "  format      " << j["format"].get<std::string>() << "\n";
  if (j.contains("samples")) {
    out << "  points      " << j["points"] << "\n  samples     " << j["samples"]
        << "\n  start frame " << j["start_frame"] << "\n  sample rate " << j["sample_rate"] << "\n";
  } else {
    out << "  points      " << j["points"] << "\n  vertices    " << j["vertices"] << "\n";
    if (j.contains("time_codes") && !j["time_codes"].empty()) {
      const auto& t = j["time_codes"];
      out << "  time codes  " << t.front().get<double>() << " .. " << t.back().get<double>() << " ("
          << t.size() << " samples; shown: the first)\n";
    }
    out << "  primitives  " << j["primitives"] << " (" << j["open_curves"] << " open curves, "
        << j["closed_polygons"] << " closed polygons)\n";
    if (j.contains("vertices_per_primitive")) {
      const auto& v = j["vertices_per_primitive"];
      char mean[32];
      std::snprintf(mean, sizeof(mean), "%.2f", v["mean"].get<double>());
      out << "  per prim    " << v["min"] << " min, " << mean << " mean, " << v["max"]
          << " max vertices\n";
    }
  }
  if (j.contains("bounds") && !j["bounds"].is_null()) {
    const auto& b = j["bounds"];
    char line[256];
    std::snprintf(line, sizeof(line), "  bounds      (%g, %g, %g) .. (%g, %g, %g)\n",
                  b["min"][0].get<double>(), b["min"][1].get<double>(), b["min"][2].get<double>(),
                  b["max"][0].get<double>(), b["max"][1].get<double>(), b["max"][2].get<double>());
    out << line;
  }
  if (j.contains("attributes") && !j["attributes"].empty()) {
    out << "  attributes\n";
    for (const auto& a : j["attributes"]) {
      // Formatted with snprintf: GCC 12 warns falsely (-Wrestrict) on string concatenation here.
      char type[64];
      const int size = a["size"].get<int>();
      std::snprintf(type, sizeof(type), size > 1 ? "%s[%d]%s" : "%s%.0d%s",
                    a["type"].get<std::string>().c_str(), size > 1 ? size : 0,
                    a["array"].get<bool>() ? " array" : "");
      char line[256];
      std::snprintf(line, sizeof(line), "    %-9s %-20s %-18s %s\n",
                    a["domain"].get<std::string>().c_str(), a["name"].get<std::string>().c_str(),
                    type, a["qualifier"].get<std::string>().c_str());
      out << line;
    }
  }
  if (j.contains("groups") && !j["groups"].empty()) {
    out << "  groups\n";
    for (const auto& g : j["groups"]) {
      out << "    " << g["domain"].get<std::string>() << " " << g["name"].get<std::string>() << " ("
          << g["members"] << " members)\n";
    }
  }
  return out.str();
}

}  // namespace

std::string describe_file(const std::filesystem::path& path, bool as_json,
                          io::Warnings& r_warnings) {
  ordered_json j;
  if (io::is_point_cache(path)) {
    const io::PointCache cache = io::read_pc2(path);
    j["file"] = path.string();
    j["format"] = format_name(path);
    j["points"] = cache.points_num;
    j["samples"] = cache.samples_num;
    j["start_frame"] = cache.start_frame;
    j["sample_rate"] = cache.sample_rate;
    j["bounds"] = bounds_json(compute_bounds(cache.positions));
  } else if (io::format_suffix(path) == ".usda") {
    // A layer: the curves at their first time code, and the time codes it holds.
    const io::UsdLayer layer(path);
    const std::vector<double> times = layer.time_codes();
    j = describe_geometry(layer.geometry(std::nullopt, &r_warnings), path);
    j["time_codes"] = times;
    j["time_codes_per_second"] = layer.metadata_number("timeCodesPerSecond");
  } else {
    j = describe_geometry(io::read_geometry(path, &r_warnings), path);
  }
  if (as_json) {
    j["warnings"] = r_warnings;
    return j.dump(2) + "\n";
  }
  return to_text(j);
}

}  // namespace hair::app
