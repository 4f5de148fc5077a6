#include "hair/io/formats.h"

#include <gtest/gtest.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkIdList.h>
#include <vtkNew.h>
#include <vtkPolyData.h>
#include <vtkXMLPolyDataReader.h>

#include <cstring>
#include <fstream>

#include "hair/io/file_util.h"
#include "test_data.h"

namespace hair::io {
namespace {

namespace fs = std::filesystem;

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

template <class T>
void put(std::vector<std::uint8_t>& out, T v) {
  const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
  out.insert(out.end(), p, p + sizeof(T));
}

TEST(Formats, SharedTressFXFilesHaveTheDocumentedCounts) {
  struct Case {
    const char* file;
    int strands;
    int points_per_strand;
  };
  const Case cases[] = {{"tressfx_ponytail/front_top.tfx", 876, 16},
                        {"tressfx_ponytail/side.tfx", 3066, 16},
                        {"tressfx_ponytail/back.tfx", 517, 16},
                        {"tressfx_ponytail/tail.tfx", 474, 16},
                        {"tressfx_bear/bear.tfx", 48113, 4},
                        {"tressfx_ratboy/Ratboy_mohawk.tfx", 2228, 32},
                        {"sintel/GEO-sintel_hair_emit.001-sintel_hair.tfx", 228, 32}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.file);
    const CurveSet curves = read_curves(test::data_path(c.file));
    EXPECT_EQ(curves.curves_num(), c.strands);
    EXPECT_EQ(curves.points_num(), c.strands * c.points_per_strand);
    for (const Vec3f& p : curves.positions()) ASSERT_TRUE(p.allFinite());
  }
  const CurveSet ratboy = read_curves(test::data_path("tressfx_ratboy/Ratboy_mohawk.tfx"));
  EXPECT_TRUE(ratboy.curve_attributes().contains("uv"));
  EXPECT_TRUE(ratboy.point_attributes().contains("inverse_mass"));
}

TEST(Formats, SharedMeshesAndCacheHaveTheDocumentedCounts) {
  const Mesh ratboy = read_mesh(test::data_path("tressfx_ratboy/Ratboy_body.tfxmesh"));
  EXPECT_EQ(ratboy.points_num(), 12909);
  EXPECT_EQ(ratboy.faces_num(), 25814);
  EXPECT_TRUE(ratboy.point_attributes().contains("N"));
  const Mesh head = read_mesh(test::data_path("tressfx_ponytail/ponytail_head_and_bands.obj"));
  EXPECT_EQ(head.points_num(), 6135);
  EXPECT_EQ(head.faces_num(), 10720);
  const Mesh bear = read_mesh(test::data_path("tressfx_bear/bear_bindpose_from_sdkmesh.obj"));
  EXPECT_GE(bear.points_num(), 21481);
  const PointCache walk = read_pc2(test::data_path("tressfx_bear/bear_body_walk_41f.pc2.sc"));
  EXPECT_EQ(walk.samples_num, 41);
  EXPECT_EQ(walk.sample_rate,
            1.0f);  // PC2 stores frames between samples; the 30 fps is not in the file
  EXPECT_EQ(walk.points_num, 21481);  // the body: the first 21,481 of the OBJ's vertices
  EXPECT_EQ(bear.points_num(), 31175);
  const Mesh mh = read_mesh(test::data_path("makehuman_head/head_from_body_y_gt_7.obj"));
  EXPECT_GT(mh.faces_num(), 0);
  const Mesh sintel = read_mesh(test::data_path("sintel/sintel.obj"));
  EXPECT_GT(sintel.faces_num(), 0);
  const Mesh cap = read_mesh(test::data_path("makehuman_head/helper_hair_scalp_cap.obj"));
  EXPECT_GT(cap.faces_num(), 0);
  for (const Mesh* m : {&ratboy, &head, &bear, &mh, &sintel, &cap}) {
    for (const Vec3f& p : m->positions()) ASSERT_TRUE(p.allFinite());
  }
}

TEST(Formats, ObjRoundTripsCurvesAndFaces) {
  test::TempDir dir;
  write_text(dir / "in.obj",
             "# test\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0.5\nvt 0 0\nf 1/1 2/1 3/1\nf -4 -2 -1\nl 1 "
             "2 3 4\n");
  Warnings warnings;
  const Geometry g = read_obj(dir / "in.obj", &warnings);
  EXPECT_EQ(g.prims_num(), 3);
  EXPECT_EQ(g.prim_closed, (std::vector<std::uint8_t>{1, 1, 0}));
  EXPECT_EQ(g.vertex_points, (std::vector<int>{0, 1, 2, 0, 2, 3, 0, 1, 2, 3}));
  EXPECT_EQ(warnings.size(), 1u);  // the vt reference is not read, and says so
  write_geometry(dir / "out.obj", g);
  const Geometry back = read_obj(dir / "out.obj");
  test::expect_same_geometry(g, back, "obj");
}

TEST(Formats, ObjErrorsNameTheLine) {
  test::TempDir dir;
  write_text(dir / "bad.obj", "v 0 0 0\nv 1 0 x\n");
  try {
    read_obj(dir / "bad.obj");
    FAIL();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("line 2"), std::string::npos) << e.what();
  }
  write_text(dir / "bad2.obj", "v 0 0 0\nf 1 2 3\n");
  EXPECT_THROW(read_obj(dir / "bad2.obj"), IoError);
}

TEST(Formats, ReadsAHandBuiltCyHairFile) {
  std::vector<std::uint8_t> bytes;
  bytes.insert(bytes.end(), {'H', 'A', 'I', 'R'});
  put<std::uint32_t>(bytes, 2);          // strands
  put<std::uint32_t>(bytes, 5);          // points
  put<std::uint32_t>(bytes, 1 | 2 | 4);  // segments, points, thickness
  put<std::uint32_t>(bytes, 0);
  put<float>(bytes, 0.1f);
  put<float>(bytes, 0.0f);
  for (int i = 0; i < 3; ++i) put<float>(bytes, 1.0f);
  bytes.resize(128, 0);
  put<std::uint16_t>(bytes, 1);  // 2 points
  put<std::uint16_t>(bytes, 2);  // 3 points
  for (int i = 0; i < 15; ++i) put<float>(bytes, float(i));
  for (int i = 0; i < 5; ++i) put<float>(bytes, 0.5f + float(i));
  const Geometry g = read_cyhair_bytes(bytes, "t.hair");
  EXPECT_EQ(g.prim_offsets, (std::vector<int>{0, 2, 5}));
  EXPECT_EQ(positions_of(g, "t")[4], Vec3f(12, 13, 14));
  EXPECT_EQ(g.points.find("width")->values<float>()[4], 4.5f);
  bytes.resize(bytes.size() - 4);  // truncated thickness array
  EXPECT_THROW(read_cyhair_bytes(bytes, "t.hair"), IoError);
}

TEST(Formats, Pc2RejectsSizeMismatch) {
  std::vector<std::uint8_t> bytes;
  const char sig[12] = "POINTCACHE2";
  bytes.insert(bytes.end(), sig, sig + 12);
  put<std::int32_t>(bytes, 1);
  put<std::int32_t>(bytes, 2);
  put<float>(bytes, 1.0f);
  put<float>(bytes, 24.0f);
  put<std::int32_t>(bytes, 2);
  for (int i = 0; i < 12; ++i) put<float>(bytes, float(i));
  const PointCache c = read_pc2_bytes(bytes, "t.pc2");
  EXPECT_EQ(c.sample(1)[1], Vec3f(9, 10, 11));
  bytes.pop_back();
  EXPECT_THROW(read_pc2_bytes(bytes, "t.pc2"), IoError);
}

TEST(Formats, UnknownSuffixesAreClearErrors) {
  try {
    read_geometry("groom.abc");
    FAIL();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("groom.abc"), std::string::npos);
  }
  EXPECT_THROW(read_geometry("/nonexistent/groom.bgeo.sc"), IoError);
}

TEST(Formats, TressFXTruncationIsAnError) {
  auto bytes = read_file_bytes(test::data_path("tressfx_ponytail/tail.tfx"));
  bytes.resize(bytes.size() - 12);
  try {
    read_tressfx_bytes(bytes, "tail.tfx");
    FAIL();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }
}

TEST(Formats, VtpPutsLinesBeforePolygonsWithTheirCellData) {
  // A triangle, a polyline, a quad: VTK stores the line first, then both polygons, and the
  // primitive attributes must follow that order.
  Geometry g;
  g.vertex_points = {0, 1, 2, 3, 4, 5, 6, 7, 8};
  g.prim_offsets = {0, 3, 5, 9};
  g.prim_closed = {1, 0, 1};
  g.points = AttributeSet(9);
  g.vertices = AttributeSet(9);
  Attribute& p = g.points.add("P", AttrType::Float32, 3);
  std::vector<float> xyz(27);
  for (int i = 0; i < 27; ++i) xyz[i] = 0.5f * float(i);
  p.set_values<float>(xyz);
  g.prims = AttributeSet(3);
  g.prims.add("id", AttrType::Int32, 1).set_values<std::int32_t>({10, 11, 12});
  test::TempDir dir;
  write_vtp(dir / "mixed.vtp", g, 0.5, nullptr);

  vtkNew<vtkXMLPolyDataReader> reader;
  reader->SetFileName((dir / "mixed.vtp").c_str());
  reader->Update();
  vtkPolyData* poly = reader->GetOutput();
  ASSERT_EQ(poly->GetNumberOfPoints(), 9);
  ASSERT_EQ(poly->GetNumberOfLines(), 1);
  ASSERT_EQ(poly->GetNumberOfPolys(), 2);
  const auto cell = [](vtkCellArray* cells, vtkIdType i) {
    vtkNew<vtkIdList> ids;
    cells->GetCellAtId(i, ids);
    std::vector<vtkIdType> out;
    for (vtkIdType k = 0; k < ids->GetNumberOfIds(); ++k) out.push_back(ids->GetId(k));
    return out;
  };
  EXPECT_EQ(cell(poly->GetLines(), 0), (std::vector<vtkIdType>{3, 4}));
  EXPECT_EQ(cell(poly->GetPolys(), 0), (std::vector<vtkIdType>{0, 1, 2}));
  EXPECT_EQ(cell(poly->GetPolys(), 1), (std::vector<vtkIdType>{5, 6, 7, 8}));
  vtkDataArray* id = poly->GetCellData()->GetArray("id");
  ASSERT_NE(id, nullptr);
  EXPECT_EQ(id->GetTuple1(0), 11);
  EXPECT_EQ(id->GetTuple1(1), 10);
  EXPECT_EQ(id->GetTuple1(2), 12);
  double point[3];
  poly->GetPoint(7, point);
  EXPECT_EQ(point[0], 10.5);
  EXPECT_EQ(point[2], 11.5);
}

}  // namespace
}  // namespace hair::io
