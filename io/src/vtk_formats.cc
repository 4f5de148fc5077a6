// VTK XML PolyData (.vtp) and ParaView collections (.pvd).
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkDoubleArray.h>
#include <vtkFieldData.h>
#include <vtkFloatArray.h>
#include <vtkIdTypeArray.h>
#include <vtkIntArray.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkStringArray.h>
#include <vtkTypeInt64Array.h>
#include <vtkXMLPolyDataWriter.h>

#include <cmath>
#include <limits>
#include <mutex>

#include "hair/io/file_util.h"
#include "hair/io/formats.h"

namespace hair::io {
namespace {

/// Whether `order` lists 0, 1, 2, ... (elements written as they are stored).
bool is_identity(std::span<const std::int64_t> order) {
  for (std::size_t i = 0; i < order.size(); ++i) {
    if (order[i] != static_cast<std::int64_t>(i)) return false;
  }
  return true;
}

template <class VtkArray, class T>
vtkSmartPointer<vtkAbstractArray> numeric_array(const Attribute& a,
                                                std::span<const std::int64_t> order,
                                                bool identity) {
  auto array = vtkSmartPointer<VtkArray>::New();
  array->SetName(a.name().c_str());
  const auto values = a.values<T>();
  if (!a.is_array()) {
    const int k = a.tuple_size();
    array->SetNumberOfComponents(k);
    array->SetNumberOfTuples(static_cast<vtkIdType>(order.size()));
    auto* const out = array->GetPointer(0);
    if (identity) {
      std::copy(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(order.size()) * k,
                out);
    } else {
      for (std::size_t i = 0; i < order.size(); ++i) {
        for (int c = 0; c < k; ++c) out[i * k + c] = values[order[i] * k + c];
      }
    }
    return array;
  }
  // Variable-length arrays: pad to the longest element.
  const auto offsets = a.array_offsets();
  std::int64_t width = 1;
  for (std::int64_t e = 0; e < a.size(); ++e) width = std::max(width, offsets[e + 1] - offsets[e]);
  T pad;
  if constexpr (std::is_floating_point_v<T>)
    pad = std::numeric_limits<T>::quiet_NaN();
  else
    pad = T(-1);
  array->SetNumberOfComponents(static_cast<int>(width));
  array->SetNumberOfTuples(static_cast<vtkIdType>(order.size()));
  for (std::size_t i = 0; i < order.size(); ++i) {
    const std::int64_t e = order[i];
    for (std::int64_t c = 0; c < width; ++c) {
      const std::int64_t at = offsets[e] + c;
      array->SetTypedComponent(vtkIdType(i), int(c), at < offsets[e + 1] ? values[at] : pad);
    }
  }
  return array;
}

/// Converts one attribute, its elements in `order` (`identity`: is_identity(order)); returns
/// the array(s) to add (two for array attributes).
std::vector<vtkSmartPointer<vtkAbstractArray>> to_vtk(const Attribute& a,
                                                      std::span<const std::int64_t> order,
                                                      bool identity) {
  std::vector<vtkSmartPointer<vtkAbstractArray>> out;
  switch (a.type()) {
    case AttrType::Float32:
      out.push_back(numeric_array<vtkFloatArray, float>(a, order, identity));
      break;
    case AttrType::Float64:
      out.push_back(numeric_array<vtkDoubleArray, double>(a, order, identity));
      break;
    case AttrType::Int32:
      out.push_back(numeric_array<vtkIntArray, std::int32_t>(a, order, identity));
      break;
    case AttrType::Int64:
      out.push_back(numeric_array<vtkTypeInt64Array, std::int64_t>(a, order, identity));
      break;
    case AttrType::String: {
      auto array = vtkSmartPointer<vtkStringArray>::New();
      array->SetName(a.name().c_str());
      const auto values = a.values<std::string>();
      if (a.is_array()) {
        const auto offsets = a.array_offsets();
        array->SetNumberOfValues(static_cast<vtkIdType>(order.size()));
        for (std::size_t i = 0; i < order.size(); ++i) {
          std::string joined;
          for (std::int64_t v = offsets[order[i]]; v < offsets[order[i] + 1]; ++v) {
            joined += (joined.empty() ? "" : ",") + values[v];
          }
          array->SetValue(vtkIdType(i), joined);
        }
      } else {
        const int k = a.tuple_size();
        array->SetNumberOfComponents(k);
        array->SetNumberOfTuples(static_cast<vtkIdType>(order.size()));
        for (std::size_t i = 0; i < order.size(); ++i) {
          for (int c = 0; c < k; ++c)
            array->SetValue(vtkIdType(i * k + c), values[order[i] * k + c]);
        }
      }
      out.push_back(array);
      break;
    }
  }
  if (a.is_array()) {
    auto count = vtkSmartPointer<vtkIntArray>::New();
    count->SetName((a.name() + "_count").c_str());
    count->SetNumberOfTuples(static_cast<vtkIdType>(order.size()));
    const auto offsets = a.array_offsets();
    for (std::size_t i = 0; i < order.size(); ++i) {
      count->SetValue(vtkIdType(i), static_cast<int>((offsets[order[i] + 1] - offsets[order[i]]) /
                                                     a.tuple_size()));
    }
    out.push_back(count);
  }
  return out;
}

}  // namespace

void write_vtp(const std::filesystem::path& path, const Geometry& g, double time,
               Warnings* r_warnings) {
  validate_geometry(g, path);
  warn_index_pairs_not_written(g, path, r_warnings);
  // One VTK pipeline at a time: outputs of a frame are written side by side, and VTK does not
  // promise that two writers on different threads share nothing.
  static std::mutex vtk_mutex;
  const std::lock_guard<std::mutex> lock(vtk_mutex);
  const std::vector<Vec3f> positions = positions_of(g, path);
  vtkNew<vtkPolyData> poly;
  vtkNew<vtkFloatArray> coordinates;
  coordinates->SetNumberOfComponents(3);
  coordinates->SetNumberOfTuples(static_cast<vtkIdType>(positions.size()));
  float* xyz = coordinates->GetPointer(0);
  for (const Vec3f& p : positions) {
    *xyz++ = p.x();
    *xyz++ = p.y();
    *xyz++ = p.z();
  }
  vtkNew<vtkPoints> points;
  points->SetData(coordinates);
  poly->SetPoints(points);
  // VTK orders cells as lines, then polygons: cell data follows that order. Each kind's
  // offsets and connectivity are filled whole (64-bit, VTK 9's storage).
  vtkNew<vtkCellArray> lines;
  vtkNew<vtkCellArray> polys;
  std::vector<std::int64_t> cell_order;
  for (const bool closed : {false, true}) {
    std::int64_t cells_num = 0, corners = 0;
    for (int prim = 0; prim < g.prims_num(); ++prim) {
      if ((g.prim_closed[prim] != 0) != closed) continue;
      ++cells_num;
      corners += g.prim_offsets[prim + 1] - g.prim_offsets[prim];
    }
    vtkNew<vtkTypeInt64Array> offsets;
    vtkNew<vtkTypeInt64Array> connectivity;
    offsets->SetNumberOfValues(static_cast<vtkIdType>(cells_num + 1));
    connectivity->SetNumberOfValues(static_cast<vtkIdType>(corners));
    auto* offset = offsets->GetPointer(0);
    auto* corner = connectivity->GetPointer(0);
    std::int64_t at = 0;
    *offset++ = 0;
    for (int prim = 0; prim < g.prims_num(); ++prim) {
      if ((g.prim_closed[prim] != 0) != closed) continue;
      for (int v = g.prim_offsets[prim]; v < g.prim_offsets[prim + 1]; ++v)
        *corner++ = g.vertex_points[v];
      at += g.prim_offsets[prim + 1] - g.prim_offsets[prim];
      *offset++ = at;
      cell_order.push_back(prim);
    }
    (closed ? polys : lines)->SetData(offsets, connectivity);
  }
  poly->SetLines(lines);
  poly->SetPolys(polys);
  const bool cells_in_order = is_identity(cell_order);

  std::vector<std::int64_t> point_order(g.points_num());
  for (std::int64_t i = 0; i < g.points_num(); ++i) point_order[i] = i;
  for (const Attribute& a : g.points.all()) {
    if (a.name() == "P") continue;
    for (auto& array : to_vtk(a, point_order, true)) poly->GetPointData()->AddArray(array);
  }
  if (!g.vertices.empty()) {
    if (g.has_identity_topology()) {
      for (const Attribute& a : g.vertices.all()) {
        if (poly->GetPointData()->HasArray(a.name().c_str())) continue;
        for (auto& array : to_vtk(a, point_order, true)) poly->GetPointData()->AddArray(array);
      }
    } else if (r_warnings != nullptr) {
      r_warnings->push_back(path.string() +
                            ": VTK has no vertex attributes for shared points; vertex attributes "
                            "not written");
    }
  }
  for (const Attribute& a : g.prims.all()) {
    for (auto& array : to_vtk(a, cell_order, cells_in_order)) poly->GetCellData()->AddArray(array);
  }
  const std::int64_t one = 0;
  for (const Attribute& a : g.detail.all()) {
    for (auto& array : to_vtk(a, std::span<const std::int64_t>(&one, 1), true)) {
      poly->GetFieldData()->AddArray(array);
    }
  }
  vtkNew<vtkDoubleArray> time_value;
  time_value->SetName("TimeValue");
  time_value->SetNumberOfTuples(1);
  time_value->SetValue(0, time);
  poly->GetFieldData()->AddArray(time_value);

  write_via_temporary(path, [&](const std::filesystem::path& tmp) {
    vtkNew<vtkXMLPolyDataWriter> writer;
    writer->SetFileName(tmp.c_str());
    writer->SetInputData(poly);
    writer->SetDataModeToAppended();
    // Raw appended bytes, not base64 (VTK's default): a quarter smaller, and base64 went
    // through the stream three bytes at a time (most of a frame's .vtp writing time).
    writer->EncodeAppendedDataOff();
    writer->SetCompressorTypeToLZ4();  // several times faster than zlib; VTK and ParaView read it
    writer->SetHeaderTypeToUInt64();
    if (writer->Write() != 1) throw IoError(path, "VTK could not write the file");
  });
}

}  // namespace hair::io
