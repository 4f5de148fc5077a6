#include "hair/io/usd.h"

#include <gtest/gtest.h>

#include <fstream>
#include <limits>

#include "hair/io/file_util.h"
#include "hair/io/formats.h"
#include "test_data.h"

namespace hair::io {
namespace {

namespace fs = std::filesystem;

CurveSet make_curves(std::initializer_list<int> counts) {
  return CurveSet(std::span<const int>(counts.begin(), counts.size()));
}

/// Two curves (3 and 2 points) carrying one attribute of every kind USD output maps.
Geometry sample_curves(float z = 0.0f) {
  const int counts[] = {3, 2};
  CurveSet curves(counts);
  const Vec3f p[] = {{0, 0, z}, {0, 1, z}, {0, 2.5f, z}, {1, 0, z}, {1, -1e-7f, z}};
  std::copy(std::begin(p), std::end(p), curves.positions_for_write().begin());
  Geometry g = from_curves(curves);
  Attribute& v = g.points.add("v", AttrType::Float32, 3);
  v.set_qualifier("vector");
  v.set_values<float>({1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15});
  Attribute& cd = g.points.add("Cd", AttrType::Float32, 3);
  cd.set_qualifier("color");
  cd.set_values<float>(std::vector<float>(15, 0.5f));
  g.points.add("width", AttrType::Float32, 1).set_values<float>({0.1f, 0.2f, 0.3f, 0.4f, 0.5f});
  Attribute& orient = g.points.add("orient", AttrType::Float32, 4);
  orient.set_qualifier("quaternion");
  orient.set_values<float>(
      {0, 0, 0, 1, 0.5f, 0.5f, 0.5f, 0.5f, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0});
  g.points.add("rest", AttrType::Float64, 3).set_values<double>(std::vector<double>(15, 0.25));
  g.points.add("wide", AttrType::Float32, 5).set_values<float>(std::vector<float>(25, -1.5f));
  g.prims.add("id", AttrType::Int32, 1).set_values<std::int32_t>({7, 8});
  g.prims.add("big", AttrType::Int64, 1).set_values<std::int64_t>({std::int64_t(1) << 40, -3});
  g.prims.add("name", AttrType::String, 1).set_values<std::string>({"left \"strand\"", "right\\"});
  Attribute& guides = g.prims.add("guides", AttrType::Int32, 1, true);
  guides.set_arrays<std::int32_t>({0, 3, 4}, {4, 5, 6, 9});
  Attribute& weights = g.prims.add("weights", AttrType::Float32, 1, true);
  weights.set_arrays<float>({0, 3, 4}, {0.5f, 0.25f, 0.25f, 1.0f});
  g.detail.add("groom_name", AttrType::String, 1).set_values<std::string>({"test"});
  return g;
}

TEST(Usd, StaticLayerRoundTripsEveryAttributeKind) {
  test::TempDir dir;
  const Geometry g = sample_curves();
  Warnings warnings;
  write_usda(dir / "a.usda", g, UsdOptions{}, &warnings);
  EXPECT_TRUE(warnings.empty()) << warnings.front();
  const Geometry back = read_usda(dir / "a.usda");
  test::expect_same_geometry(g, back, "usda round trip");
  // And a second write of what was read is byte-identical.
  write_usda(dir / "b.usda", back, UsdOptions{});
  EXPECT_EQ(read_file_bytes(dir / "a.usda"), read_file_bytes(dir / "b.usda"));
}

TEST(Usd, WritesSchemaNamesAndStageMetadata) {
  UsdOptions options;
  options.fps = 30;
  options.up_axis = "Z";
  options.meters_per_unit = 0.01;
  const std::string text = encode_usda(sample_curves(), options, "x.usda");
  for (const char* expected :
       {"upAxis = \"Z\"", "metersPerUnit = 0.01", "timeCodesPerSecond = 30",
        "defaultPrim = \"hair\"", "def BasisCurves \"curves\"", "uniform token type = \"linear\"",
        "int[] curveVertexCounts = [3, 2]",
        "point3f[] points = [(0, 0, 0), (0, 1, 0), (0, 2.5, 0), (1, 0, 0), (1, -1e-07, 0)]",
        "vector3f[] velocities = [(1, 2, 3)", "color3f[] primvars:displayColor",
        "float[] widths = [0.1, 0.2",
        "quatf[] primvars:orient = [(1, 0, 0, 0), (0.5, 0.5, 0.5, 0.5), (0, 1, 0, 0)",
        "float[] primvars:wide = [-1.5, -1.5", "elementSize = 5",
        "int64[] primvars:big = [1099511627776, -3]",
        "string[] primvars:name = [\"left \\\"strand\\\"\", \"right\\\\\"]",
        "int[] primvars:guides = [4, 5, 6, 9, -1, -1]", "int[] primvars:guides_count = [3, 1]",
        "float3[] extent = [(-0.25, -0.2500001, -0.25), (1.25, 2.75, 0.25)]"}) {
    EXPECT_NE(text.find(expected), std::string::npos) << expected;
  }
}

TEST(Usd, PscaleBecomesTwiceTheWidthAndAFallbackWidthIsConstant) {
  Geometry g = from_curves(make_curves({2}));
  g.prims.add("pscale", AttrType::Float32, 1).set_values<float>({0.5f});
  std::string text = encode_usda(g, UsdOptions{}, "x.usda");
  EXPECT_NE(text.find("float[] widths = [1] (\n            interpolation = \"uniform\""),
            std::string::npos)
      << text;
  UsdOptions options;
  options.meters_per_unit = 0.01;
  text = encode_usda(from_curves(make_curves({2})), options, "x.usda");
  EXPECT_NE(text.find("float[] widths = [0.01] (\n            interpolation = \"constant\""),
            std::string::npos);
}

TEST(Usd, SequenceSamplesPointsAndOnlyTheAttributesThatChange) {
  test::TempDir dir;
  UsdSequenceWriter writer(dir / "seq.usda", UsdOptions{});
  for (int frame = 1; frame <= 3; ++frame) {
    Geometry g = sample_curves(float(frame));
    if (frame == 3) g.prims.find_for_write("id")->values_for_write<std::int32_t>()[0] = 70;
    writer.add_frame(g, frame);
  }
  EXPECT_FALSE(fs::exists(dir / "seq.usda"));
  writer.finish();
  const std::string text(reinterpret_cast<const char*>(read_file_bytes(dir / "seq.usda").data()),
                         fs::file_size(dir / "seq.usda"));
  EXPECT_NE(text.find("startTimeCode = 1"), std::string::npos);
  EXPECT_NE(text.find("endTimeCode = 3"), std::string::npos);
  EXPECT_NE(text.find("point3f[] points.timeSamples = {"), std::string::npos);
  EXPECT_NE(text.find("int[] primvars:id (\n            interpolation = \"uniform\"\n        )\n   "
                      "     int[] primvars:id.timeSamples"),
            std::string::npos);
  EXPECT_NE(text.find("color3f[] primvars:displayColor = ["), std::string::npos)
      << "unchanged: not sampled";
  for (const auto& entry : fs::directory_iterator(dir.path())) {
    EXPECT_EQ(entry.path().filename(), "seq.usda") << "temporary files are removed";
  }

  const UsdLayer layer(dir / "seq.usda");
  EXPECT_EQ(layer.time_codes(), (std::vector<double>{1, 2, 3}));
  EXPECT_EQ(layer.metadata_number("timeCodesPerSecond"), 24.0);
  for (int frame = 1; frame <= 3; ++frame) {
    Geometry expected = sample_curves(float(frame));
    if (frame == 3) expected.prims.find_for_write("id")->values_for_write<std::int32_t>()[0] = 70;
    test::expect_same_geometry(expected, layer.geometry(frame), "frame " + std::to_string(frame));
  }
  // Between samples positions interpolate; ints are held; outside the range the end is held.
  const Geometry mid = layer.geometry(2.5);
  EXPECT_FLOAT_EQ(mid.points.find("P")->values<float>()[2], 2.5f);
  EXPECT_EQ(mid.prims.find("id")->values<std::int32_t>()[0], 7);
  EXPECT_FLOAT_EQ(layer.geometry(10.0).points.find("P")->values<float>()[2], 3.0f);
  EXPECT_FLOAT_EQ(layer.geometry().points.find("P")->values<float>()[2], 1.0f)
      << "no time: earliest sample";
}

TEST(Usd, TopologyChangeInASequenceFailsAndLeavesNothing) {
  test::TempDir dir;
  {
    UsdSequenceWriter writer(dir / "seq.usda", UsdOptions{});
    writer.add_frame(from_curves(make_curves({3, 2})), 1);
    try {
      writer.add_frame(from_curves(make_curves({2, 3})), 2);
      FAIL() << "no error";
    } catch (const IoError& e) {
      EXPECT_NE(std::string(e.what()).find("time code 2: the curve topology"), std::string::npos)
          << e.what();
    }
  }
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

TEST(Usd, UnwritableGeometryIsRefusedNamingTheElement) {
  Geometry closed =
      from_mesh(Mesh({Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0)}, {0, 3}, {0, 1, 2}));
  EXPECT_THROW(
      {
        try {
          encode_usda(closed, UsdOptions{}, "m.usda");
        } catch (const IoError& e) {
          EXPECT_NE(std::string(e.what()).find("primitive 0 is a closed polygon"),
                    std::string::npos);
          throw;
        }
      },
      IoError);
  try {
    encode_usda(from_curves(make_curves({2, 1})), UsdOptions{}, "m.usda");
    FAIL();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("curve 1 has 1 vertex"), std::string::npos) << e.what();
  }
  Geometry g = from_curves(make_curves({2}));
  g.groups.push_back({AttrDomain::Primitive, "left", {1}});
  Warnings warnings;
  encode_usda(g, UsdOptions{}, "g.usda", &warnings);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("group 'left' is not written"), std::string::npos);
}

struct BadLayer {
  std::string text;
  const char* message;
};

TEST(Usd, BadLayersNameTheLineOrPrim) {
  const std::string head =
      "#usda 1.0\ndef BasisCurves \"c\"\n{\n    uniform token type = \"linear\"\n";
  const BadLayer cases[] = {
      {"not usd", "not a USD ASCII layer"},
      {"PXR-USDC binary", "binary USD crate"},
      {"#usda 1.0\ndef BasisCurves \"c\"\n{\n    point3f[] points = [(0, 0, 0), (1, 1)]\n}\n",
       "line 4: array elements of different sizes"},
      {"#usda 1.0\ndef BasisCurves \"c\" {\n    int[] curveVertexCounts = [2\n}\n",
       "line 4: expected ','"},
      {"#usda 1.0\n", "no BasisCurves prim"},
      {"#usda 1.0\ndef \"c\" {\n  variantSet \"v\" = {}\n}\n", "variant sets are not supported"},
      {(head +
        "    int[] curveVertexCounts = [3]\n    point3f[] points = [(0, 0, 0), (1, 0, 0)]\n}\n"),
       "prim </c> property 'curveVertexCounts' (line 5): the vertex counts add up to 3 but there "
       "are 2 points"},
      {(head + "    int[] curveVertexCounts = [2]\n    point3f[] points = [(0, 0, 0), (1, 0, 0)]\n"
               "    float[] primvars:w = [1, 2, 3] (interpolation = \"vertex\")\n}\n"),
       "property 'primvars:w' (line 7): vertex interpolation needs 2 values"},
      {(head + "    uniform token wrap = \"periodic\"\n    int[] curveVertexCounts = [2]\n"
               "    point3f[] points = [(0, 0, 0), (1, 0, 0)]\n}\n"),
       "periodic (closed) curves are not supported"},
      {"#usda 1.0\ndef Xform \"x\" {\n  double3 xformOp:translate = (1, 0, 0)\n  uniform token[] "
       "xformOpOrder = [\"xformOp:translate\"]\n"
       "  def BasisCurves \"c\" {\n    int[] curveVertexCounts = [2]\n    point3f[] points = [(0, "
       "0, 0), (1, 0, 0)]\n  }\n}\n",
       "prim </x> has a transform"},
  };
  test::TempDir dir;
  for (const BadLayer& c : cases) {
    std::ofstream(dir / "bad.usda", std::ios::binary) << c.text;
    try {
      read_usda(dir / "bad.usda");
      ADD_FAILURE() << "no error for: " << c.text;
    } catch (const IoError& e) {
      EXPECT_NE(std::string(e.what()).find(c.message), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("bad.usda"), std::string::npos);
    }
  }
}

// Nesting is bounded (each level is a stack frame): a million nested tuples or twenty thousand
// nested prims are refused naming the line where the limit is crossed, not a stack overflow.
TEST(Usd, DeepNestingIsRefusedNamingTheLine) {
  test::TempDir dir;
  const std::string head = "#usda 1.0\ndef BasisCurves \"c\"\n{\n    point3f[] points = [";
  std::ofstream(dir / "tuples.usda", std::ios::binary)
      << head << std::string(1000000, '(') << std::string(1000000, ')') << "]\n}\n";
  std::string prims = "#usda 1.0\n";
  for (int i = 0; i < 20000; ++i) prims += "def \"p\" {\n";
  prims += std::string(20000, '}');
  std::ofstream(dir / "prims.usda", std::ios::binary) << prims;
  // 32 levels of tuples and 512 of prims are the limits; the first level too deep is named
  // (the 513th nested def is on line 514).
  const std::pair<const char*, const char*> cases[] = {
      {"tuples.usda", "tuples.usda: line 4: tuples nested deeper than 32 levels"},
      {"prims.usda", "prims.usda: line 514: prims nested deeper than 512 levels"},
  };
  for (const auto& [file, message] : cases) {
    try {
      read_usda(dir / file);
      ADD_FAILURE() << "no error for " << file;
    } catch (const IoError& e) {
      EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
    }
  }
  // Within the limits the same shapes read: 512 nested prims holding the curves.
  std::string deep = "#usda 1.0\n";
  for (int i = 0; i < 511; ++i) deep += "def \"p\" {\n";
  deep +=
      "def BasisCurves \"c\" {\n    int[] curveVertexCounts = [2]\n"
      "    point3f[] points = [(0, 0, 0), (1, 0, 0)]\n}\n" +
      std::string(511, '}');
  std::ofstream(dir / "deep.usda", std::ios::binary) << deep;
  EXPECT_EQ(read_usda(dir / "deep.usda").points_num(), 2);
}

TEST(Usd, ReadsCubicCurvesAsControlPointsWithAWarningAndIgnoresComments) {
  test::TempDir dir;
  std::ofstream(dir / "c.usda")
      << "#usda 1.0\n(\n    doc = \"\"\"a\nb\"\"\"\n)\n# a comment\n"
         "over \"o\" {}\ndef Scope \"s\" (\n  kind = \"group\"\n)\n{\n"
         "  def BasisCurves \"c\" ( prepend apiSchemas = [\"X\"] )\n  {\n"
         "    uniform token basis = \"bspline\"\n    int[] curveVertexCounts = [4]\n"
         "    point3f[] points = [(0,0,0), (1,0,0), (2,0,0), (3,0,0),]  # trailing comma\n"
         "    custom string userProperties:note = \"n\"\n    rel material:binding = </m>\n  }\n}\n";
  Warnings warnings;
  const Geometry g = read_usda(dir / "c.usda", std::nullopt, &warnings);
  EXPECT_EQ(g.points_num(), 4);
  ASSERT_EQ(warnings.size(), 2u);
  EXPECT_NE(
      warnings[0].find("curves of type 'cubic', basis 'bspline' are read as their control points"),
      std::string::npos);
  EXPECT_NE(warnings[1].find("'userProperties:note' is not a primvar"), std::string::npos);
}

TEST(Usd, SeveralCurvePrimsAreConcatenated) {
  test::TempDir dir;
  const std::string prim =
      "    int[] curveVertexCounts = [2]\n    point3f[] points = [(0, 0, Z), (1, 0, Z)]\n"
      "    float[] widths = [Z] (interpolation = \"uniform\")\n";
  std::string text =
      "#usda 1.0\ndef BasisCurves \"a\" {\n" + prim + "}\ndef BasisCurves \"b\" {\n" + prim + "}\n";
  for (int i = 0; i < 6; ++i) text.replace(text.find('Z'), 1, i < 3 ? "1" : "0");
  std::ofstream(dir / "two.usda") << text;
  const Geometry g = read_usda(dir / "two.usda");
  ASSERT_EQ(g.prims_num(), 2);
  EXPECT_EQ(g.prim_offsets, (std::vector<int>{0, 2, 4}));
  EXPECT_FLOAT_EQ(g.points.find("P")->values<float>()[11], 0.0f);
  EXPECT_EQ(g.prims.find("width")->values<float>()[0], 1.0f);
}

}  // namespace
}  // namespace hair::io
