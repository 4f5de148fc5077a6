#include "hair/io/houdini.h"

#include <blosc.h>
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cstring>
#include <fstream>
#include <random>

#include "hair/io/file_util.h"
#include "hair/io/formats.h"
#include "hjson.h"
#include "scf.h"
#include "test_data.h"

namespace hair::io {
namespace {

namespace fs = std::filesystem;

std::vector<std::uint8_t> bytes_of(const std::string& text) { return {text.begin(), text.end()}; }

Geometry read_text(const std::string& text, Warnings* warnings = nullptr) {
  return read_houdini_bytes(bytes_of(text), "test.geo", warnings);
}

std::vector<fs::path> all_fixtures() {
  std::vector<fs::path> files;
  const fs::path dir = test::data_path("houdini");
  if (!fs::exists(dir)) return files;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (format_suffix(e.path()) == ".bgeo.sc") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

// Files with primitive types a hair tool does not use, and the type each must name.
const std::map<std::string, std::string> kUnsupported = {
    {"hf_insert_mask.1.bgeo.sc", "Volume"},
    {"physics_painter.1.bgeo.sc", "PackedGeometry"},
    {"physics_painter.2.bgeo.sc", "PackedGeometry"},
    {"retime.10.bgeo.sc", "PackedFragment"},
    {"retime.11.bgeo.sc", "PackedFragment"},
};

TEST(Houdini, EveryFixtureLoadsOrNamesTheUnsupportedConstruct) {
  const auto files = all_fixtures();
  ASSERT_EQ(files.size(), 60u) << "expected the 60 Houdini fixtures";
  for (const fs::path& f : files) {
    SCOPED_TRACE(f.filename().string());
    const auto unsupported = kUnsupported.find(f.filename().string());
    if (unsupported == kUnsupported.end()) {
      Geometry g;
      ASSERT_NO_THROW(g = read_houdini(f));
      EXPECT_TRUE(g.points.contains("P"));
      EXPECT_NO_THROW(validate_geometry(g, f));
    } else {
      try {
        read_houdini(f);
        ADD_FAILURE() << "expected an error";
      } catch (const IoError& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find(unsupported->second), std::string::npos) << what;
        EXPECT_NE(what.find(f.filename().string()), std::string::npos) << what;
      }
    }
  }
}

TEST(Houdini, KnownFixtureContents) {
  const Geometry spiral = read_houdini(test::data_path("houdini/spiral.1.bgeo.sc"));
  EXPECT_EQ(spiral.prims_num(), 4);
  EXPECT_EQ(spiral.points_num(), 188);
  for (int p = 0; p < spiral.prims_num(); ++p) EXPECT_EQ(spiral.prim_closed[p], 0);

  const Geometry branches = read_houdini(test::data_path("houdini/curve_branches.1.bgeo.sc"));
  ASSERT_EQ(branches.prims_num(), 1036);
  // 1035 curves of 11 vertices and one of 2 (nvertices_rle [11,1035,2,1]).
  EXPECT_EQ(branches.prim_offsets[1035], 1035 * 11);
  EXPECT_EQ(branches.prim_offsets[1036] - branches.prim_offsets[1035], 2);
  EXPECT_EQ(branches.points.find("Cd")->qualifier(), "color");
  EXPECT_EQ(branches.points.find("N")->qualifier(), "normal");

  const Geometry splatter = read_houdini(test::data_path("houdini/splatter.15.bgeo.sc"));
  const Attribute* neighbors = splatter.points.find("neighbors");
  ASSERT_NE(neighbors, nullptr);
  EXPECT_TRUE(neighbors->is_array());
  EXPECT_EQ(neighbors->size(), 13883);

  const Geometry repair = read_houdini(test::data_path("houdini/repair.1.bgeo.sc"));
  const Attribute* names = repair.detail.find("capt_names");
  ASSERT_NE(names, nullptr);
  EXPECT_EQ(names->type(), AttrType::String);
  EXPECT_TRUE(names->is_array());
  EXPECT_EQ(names->values<std::string>()[0], "pelvis");
}

// boneCapture (Houdini indexpair): per point 9 (bone, weight) pairs naming the 52 bones of its
// object table. Checked against what the file says elsewhere: the object table's bone names
// are the detail attribute capt_names, and every point's weights over the bones it names sum
// to 1 (a capture is a partition of unity).
TEST(Houdini, IndexPairAttributesAreRead) {
  const Geometry repair = read_houdini(test::data_path("houdini/repair.1.bgeo.sc"));
  ASSERT_EQ(repair.index_pairs.size(), 1u);
  const IndexPairAttribute& capture = repair.index_pairs[0];
  EXPECT_EQ(capture.name, "boneCapture");
  EXPECT_EQ(capture.domain, AttrDomain::Point);
  EXPECT_EQ(capture.entries, 9);
  EXPECT_EQ(capture.value_size, 1);
  EXPECT_EQ(capture.objects, 52);
  EXPECT_EQ(capture.index.size(), repair.points_num());
  ASSERT_EQ(capture.properties.size(), 2u);
  const Attribute& paths = capture.properties[0].values;
  EXPECT_EQ(paths.name(), "pCaptPath");
  const auto bones = paths.values<std::string>();
  const auto capt_names = repair.detail.find("capt_names")->values<std::string>();
  ASSERT_EQ(bones.size(), 52u);
  EXPECT_EQ(std::vector<std::string>(bones.begin(), bones.end()),
            std::vector<std::string>(capt_names.begin(), capt_names.end()));
  EXPECT_EQ(capture.properties[1].values.name(), "pCaptData");
  EXPECT_EQ(capture.properties[1].values.tuple_size(), 20);
  const auto index = capture.index.values<std::int32_t>();
  const auto weight = capture.value.values<float>();
  double worst = 0.0;
  for (std::int64_t p = 0; p < repair.points_num(); ++p) {
    double sum = 0.0;
    for (int e = 0; e < 9; ++e) {
      const std::int32_t bone = index[p * 9 + e];
      ASSERT_TRUE(bone >= -1 && bone < 52) << "point " << p << " names bone " << bone;
      if (bone >= 0) sum += weight[p * 9 + e];
    }
    worst = std::max(worst, std::abs(sum - 1.0));
  }
  EXPECT_LT(worst, 1e-4) << "weights of a point do not sum to 1";
}

TEST(Houdini, IndexPairsCannotGoIntoCurvesUnlessDropped) {
  const fs::path path = test::data_path("houdini/repair.1.bgeo.sc");
  Geometry repair = read_houdini(path);
  // (repair.1 holds polygons; the refusal comes first, naming the attribute.)
  try {
    to_curves(repair, path);
    ADD_FAILURE() << "expected an error";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("'boneCapture'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("--drop-unknown-attributes"), std::string::npos);
  }
  Warnings warnings;
  drop_index_pairs(repair, path, &warnings);
  EXPECT_TRUE(repair.index_pairs.empty());
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("'boneCapture'"), std::string::npos);
}

TEST(Houdini, AnUnknownAttributeTypeIsAnErrorUnlessDropped) {
  const std::string text = R"([
 "fileversion","18.5.506","pointcount",1,"vertexcount",0,"primitivecount",0,
 "topology",["pointref",["indices",[]]],
 "attributes",["pointattributes",[
    [["scope","public","type","numeric","name","P"],["size",3,"storage","fpreal32","values",["size",3,"storage","fpreal32","tuples",[[0,0,0]]]]],
    [["scope","public","type","blindquaternion","name","odd"],["size",1]]]],
 "primitives",[]])";
  const std::span<const std::uint8_t> bytes(reinterpret_cast<const std::uint8_t*>(text.data()),
                                            text.size());
  try {
    read_houdini_bytes(bytes, "odd.geo");
    ADD_FAILURE() << "expected an error";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("point attribute 'odd' has type 'blindquaternion'"),
              std::string::npos)
        << e.what();
  }
  set_drop_unknown_attributes(true);
  Warnings warnings;
  const Geometry g = read_houdini_bytes(bytes, "odd.geo", &warnings);
  set_drop_unknown_attributes(false);
  EXPECT_EQ(g.points.find("odd"), nullptr);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("'odd'"), std::string::npos);
}

class HoudiniRoundTrip : public ::testing::TestWithParam<std::string> {};

TEST_P(HoudiniRoundTrip, EveryValueSurvivesAllThreeEncodings) {
  const fs::path source = test::data_path("houdini/" + GetParam());
  const Geometry original = read_houdini(source);
  for (const HoudiniEncoding enc :
       {HoudiniEncoding::Ascii, HoudiniEncoding::Binary, HoudiniEncoding::BinaryCompressed}) {
    const auto bytes = encode_houdini(original, enc);
    const Geometry back = read_houdini_bytes(bytes, "roundtrip");
    test::expect_same_geometry(original, back,
                               GetParam() + " encoding " + std::to_string(int(enc)));
    // And a second generation is byte-identical to the first: output is deterministic.
    EXPECT_EQ(encode_houdini(back, enc), bytes);
  }
}

INSTANTIATE_TEST_SUITE_P(Fixtures, HoudiniRoundTrip,
                         ::testing::Values("spiral.1.bgeo.sc", "curve_branches.1.bgeo.sc",
                                           "edge_group_to_curve.1.bgeo.sc", "path_deform.1.bgeo.sc",
                                           "path_deform.2.bgeo.sc", "splatter.15.bgeo.sc",
                                           "repair.1.bgeo.sc", "skinning_converter.10.bgeo.sc"),
                         [](const auto& info) {
                           std::string n = info.param.substr(0, info.param.find(".bgeo"));
                           for (char& c : n)
                             c = std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
                           return n;
                         });

// The hair layout of the format notes: two curves, point v, prim guides/weights arrays.
const char* kHairGeo = R"([
 "fileversion","18.5.506","hasindex",false,"pointcount",6,"vertexcount",6,"primitivecount",2,
 "info",{"software":"test"},
 "topology",["pointref",["indices",[0,1,2,3,4,5]]],
 "attributes",["pointattributes",[
    [["scope","public","type","numeric","name","P","options",{"type":{"type":"string","value":"point"}}],
     ["size",3,"storage","fpreal32","values",["size",3,"storage","fpreal32","tuples",[[0,0,0],[0,1,0],[0,2,0],[1,0,0],[1,1,0],[1,2,0]]]]],
    [["scope","public","type","numeric","name","v","options",{"type":{"type":"string","value":"vector"}}],
     ["size",3,"storage","fpreal32","values",["size",3,"storage","fpreal32","arrays",[[1,2,3,4,5,6],[0,0,0,0,0,0],[-1,-1,-1,-1,-1,-0.5]]]]]],
  "primitiveattributes",[
    [["scope","public","type","arraydata","name","guides","options",{}],["storage","int32","size",1,"values",[[0,3],[3]]]],
    [["scope","public","type","arraydata","name","weights","options",{}],["storage","fpreal32","size",1,"values",[[0.7,0.3],[1.0]]]],
    [["scope","public","type","string","name","name","options",{}],["size",1,"storage","int32","strings",["a","b"],"indices",["size",1,"storage","int32","arrays",[[1,-1]]]]]]],
 "primitives",[[["type","PolygonCurve_run"],["startvertex",0,"nprimitives",2,"nvertices_rle",[3,2]]]]
])";

TEST(Houdini, ReadsTheHairLayoutWithKnownValues) {
  const Geometry g = read_text(kHairGeo);
  ASSERT_EQ(g.prims_num(), 2);
  EXPECT_EQ(g.prim_offsets, (std::vector<int>{0, 3, 6}));
  const auto p = positions_of(g, "t");
  EXPECT_EQ(p[5], Vec3f(1, 2, 0));
  const Attribute* v = g.points.find("v");
  EXPECT_EQ(v->qualifier(), "vector");
  EXPECT_EQ(v->values<float>()[3 * 5 + 0], 6.0f);
  EXPECT_EQ(v->values<float>()[3 * 5 + 2], -0.5f);
  const Attribute* guides = g.prims.find("guides");
  ASSERT_TRUE(guides->is_array());
  EXPECT_EQ(
      std::vector<std::int64_t>(guides->array_offsets().begin(), guides->array_offsets().end()),
      (std::vector<std::int64_t>{0, 2, 3}));
  EXPECT_EQ(guides->values<std::int32_t>()[1], 3);
  EXPECT_FLOAT_EQ(g.prims.find("weights")->values<float>()[0], 0.7f);
  EXPECT_EQ(g.prims.find("name")->values<std::string>()[0], "b");
  EXPECT_EQ(g.prims.find("name")->values<std::string>()[1], "");
  const CurveSet curves = to_curves(g, "t");
  EXPECT_EQ(curves.curves_num(), 2);
  EXPECT_FALSE(curves.point_attributes().contains("P"));
}

// JSON strings are UTF-8: ASCII .geo writes UTF-8 names and strings as they are and refuses
// other bytes by name (the binary encodings hold any bytes and give them back).
TEST(Houdini, GeoWritesUtf8StringsAndRefusesOtherBytes) {
  Geometry g = read_text(kHairGeo);
  Attribute* name = g.prims.find_for_write("name");
  ASSERT_NE(name, nullptr);
  name->set_values<std::string>({"caf\xc3\xa9 \xe2\x9c\x82", "b"});
  const Geometry utf8 = read_houdini_bytes(encode_houdini(g, HoudiniEncoding::Ascii), "u.geo");
  test::expect_same_geometry(g, utf8, "utf-8 in .geo");
  name->set_values<std::string>({"a", "b\xff\x01"});
  try {
    encode_houdini(g, HoudiniEncoding::Ascii, "bytes.geo");
    ADD_FAILURE() << "no error for a string that is not UTF-8";
  } catch (const IoError& e) {
    EXPECT_EQ(std::string(e.what()),
              "bytes.geo: the name or string 'b\\xff\\x01' is not UTF-8 text, which ASCII .geo "
              "cannot hold; write .bgeo or .bgeo.sc");
  }
  for (const HoudiniEncoding enc : {HoudiniEncoding::Binary, HoudiniEncoding::BinaryCompressed}) {
    const Geometry back = read_houdini_bytes(encode_houdini(g, enc), "b.bgeo");
    test::expect_same_geometry(g, back, "bytes in .bgeo");
  }
}

TEST(Houdini, ReadsOldRunsAndSinglePolys) {
  const char* text = R"(["pointcount",4,"vertexcount",7,"primitivecount",3,
   "topology",["pointref",["indices",[0,1,2,3,0,1,2]]],
   "attributes",["pointattributes",[[["scope","public","type","numeric","name","P"],
      ["size",4,"storage","fpreal32","values",["size",4,"storage","fpreal32","tuples",[[0,0,0,1],[1,0,0,1],[1,1,0,1],[0,1,0,1]]]]]]],
   "primitives",[
     [["type","run","runtype","Poly","varyingfields",["vertex"],"uniformfields",{"closed":true}],[[[0,1,2]],[[4,5,6]]]],
     [["type","Poly"],["vertex",[3],"closed",false]]]])";
  const Geometry g = read_text(text);
  EXPECT_EQ(g.prims_num(), 3);
  EXPECT_EQ(g.prim_closed, (std::vector<std::uint8_t>{1, 1, 0}));
  // Vertices are laid out primitive after primitive: 0 1 2 | 4 5 6 | 3.
  EXPECT_EQ(g.vertex_points, (std::vector<int>{0, 1, 2, 0, 1, 2, 3}));
  EXPECT_EQ(positions_of(g, "t")[2], Vec3f(1, 1, 0));
}

TEST(Houdini, DecodesPagedValuesWithPackingAndConstantPages) {
  // 3 points, page size 2: page 0 stores xyz per point; w is constant in both pages.
  const char* text = R"(["pointcount",3,"vertexcount",0,"primitivecount",0,
   "attributes",["pointattributes",[[["scope","public","type","numeric","name","P"],
     ["size",4,"storage","fpreal32","values",["size",4,"storage","fpreal32","pagesize",2,
       "packing",[3,1],"constantpageflags",[[false,true],[true,true]],
       "rawpagedata",[0,1,2, 3,4,5, 1, 6,7,8, 1]]]]]]])";
  const Geometry g = read_text(text);
  const auto v = g.points.find("P")->values<float>();
  EXPECT_EQ(std::vector<float>(v.begin(), v.end()),
            (std::vector<float>{0, 1, 2, 1, 3, 4, 5, 1, 6, 7, 8, 1}));
  const char* short_data = R"(["pointcount",3,"vertexcount",0,"primitivecount",0,
   "attributes",["pointattributes",[[["scope","public","type","numeric","name","P"],
     ["size",3,"storage","fpreal32","values",["size",3,"storage","fpreal32","pagesize",2,
       "rawpagedata",[0,1,2,3,4,5,6,7]]]]]]])";
  EXPECT_THROW(read_text(short_data), IoError);
}

TEST(Houdini, ErrorsNameTheElement) {
  const auto message = [](const char* text) {
    try {
      read_text(text);
    } catch (const IoError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(R"(["pointcount",1,"vertexcount",1,"primitivecount",1,
      "topology",["pointref",["indices",[3]]]])")
                .find("vertex 0 names point 3"),
            std::string::npos);
  EXPECT_NE(message(R"(["pointcount",1,"vertexcount",1,"primitivecount",1,
      "topology",["pointref",["indices",[0]]],
      "primitives",[[["type","NURBCurve"],["vertex",[0]]]]])")
                .find("'NURBCurve'"),
            std::string::npos);
  EXPECT_NE(message(R"(["pointcount",2,"vertexcount",0,"primitivecount",0,
      "attributes",["pointattributes",[[["scope","public","type","numeric","name","w"],
      ["size",1,"storage","fpreal32","values",["size",1,"storage","fpreal32","tuples",[[1]]]]]]]])")
                .find("point attribute 'w'"),
            std::string::npos);
  EXPECT_NE(message("[\"pointcount\",").find("test.geo: byte"), std::string::npos);
}

TEST(Houdini, WritesHoudiniStyleNamesPerEncoding) {
  const Geometry g = read_text(kHairGeo);
  const auto ascii = encode_houdini(g, HoudiniEncoding::Ascii);
  const std::string text(ascii.begin(), ascii.end());
  EXPECT_NE(text.find("\"PolygonCurve_run\""), std::string::npos);
  EXPECT_NE(text.find("\"nvertices_rle\""), std::string::npos);
  EXPECT_NE(text.find("\"arraydata\""), std::string::npos);
  EXPECT_EQ(text.find("hostname"), std::string::npos);
  const auto binary = encode_houdini(g, HoudiniEncoding::Binary);
  const hjson::Value root = hjson::parse_binary(binary);
  const hjson::Value* prims = root.find("primitives");
  ASSERT_NE(prims, nullptr);
  const hjson::Value& head = prims->as_array()[0].as_array()[0];
  EXPECT_EQ(head.find("type")->as_string(), "c_r");
  EXPECT_NE(prims->as_array()[0].as_array()[1].find("r_v"), nullptr);
  const auto& p_values =
      *root.find("attributes")->find("pointattributes")->as_array()[0].as_array()[1].find("values");
  EXPECT_NE(p_values.find("rawpagedata"), nullptr);
}

TEST(Houdini, ScContainerSplitsIntoMegabyteBlocks) {
  std::vector<std::uint8_t> payload(2'500'000);
  for (std::size_t i = 0; i < payload.size(); ++i)
    payload[i] = static_cast<std::uint8_t>((i * 7) ^ (i >> 9));
  const auto packed = scf::compress(payload);
  EXPECT_EQ(std::string(packed.begin(), packed.begin() + 4), "scf1");
  EXPECT_EQ(std::string(packed.end() - 4, packed.end()), "1fcs");
  EXPECT_EQ(scf::decompress(packed), payload);
  // Index: compressed sizes of the first two blocks, the block size, the last block's size.
  std::uint64_t index_len = 0;
  for (int i = 0; i < 8; ++i) index_len = (index_len << 8) | packed[packed.size() - 12 + i];
  EXPECT_EQ(index_len, 4u * 8u);
}

namespace {

void append_be64(std::vector<std::uint8_t>& out, std::uint64_t v) {
  for (int i = 7; i >= 0; --i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}

/// The .sc container as Houdini lays it out, one block after another: the reference the
/// parallel compressor must match byte for byte.
std::vector<std::uint8_t> serial_scf(std::span<const std::uint8_t> payload) {
  constexpr std::size_t kBlock = 1 << 20;
  std::vector<std::uint8_t> out = {'s', 'c', 'f', '1'};
  append_be64(out, 0);
  std::vector<std::uint64_t> sizes;
  std::vector<std::uint8_t> buffer(kBlock + BLOSC_MAX_OVERHEAD);
  std::size_t begin = 0, last = 0;
  do {
    const std::size_t n = std::min(kBlock, payload.size() - begin);
    const int c = blosc_compress_ctx(9, BLOSC_SHUFFLE, 4, n, payload.data() + begin, buffer.data(),
                                     buffer.size(), "lz4", 0, 1);
    EXPECT_GT(c, 0);
    out.insert(out.end(), buffer.begin(), buffer.begin() + c);
    last = n;
    begin += n;
    if (begin < payload.size()) sizes.push_back(static_cast<std::uint64_t>(c));
  } while (begin < payload.size());
  const std::size_t index_begin = out.size();
  for (const std::uint64_t c : sizes) append_be64(out, c);
  append_be64(out, kBlock);
  append_be64(out, last);
  append_be64(out, out.size() - index_begin);
  for (const char c : {'1', 'f', 'c', 's'}) out.push_back(static_cast<std::uint8_t>(c));
  return out;
}

/// A payload of `bytes` with float runs (which compress) and noise (which does not).
std::vector<std::uint8_t> mixed_payload(std::size_t bytes, unsigned seed) {
  std::vector<std::uint8_t> payload(bytes);
  std::mt19937 rng(seed);
  for (std::size_t i = 0; i < bytes; i += 4) {
    const float f =
        (i / 4096) % 3 == 0 ? static_cast<float>(rng()) : 0.001f * static_cast<float>(i % 977);
    std::memcpy(payload.data() + i, &f, std::min<std::size_t>(4, bytes - i));
  }
  return payload;
}

}  // namespace

TEST(Houdini, ScBlocksCompressInParallelToTheSerialLayout) {
  // Blocks compressed on every thread, on one thread, and one after another with blosc
  // directly: the same bytes. Sizes: empty, under one block, exactly two, a ragged tail.
  for (const std::size_t bytes :
       {std::size_t{0}, std::size_t{1000}, std::size_t{2} << 20, (std::size_t{5} << 20) + 12345}) {
    SCOPED_TRACE(bytes);
    const std::vector<std::uint8_t> payload = mixed_payload(bytes, 7);
    const std::vector<std::uint8_t> parallel = scf::compress(payload);
    std::vector<std::uint8_t> one_thread;
    {
      const tbb::global_control serial(tbb::global_control::max_allowed_parallelism, 1);
      one_thread = scf::compress(payload);
    }
    EXPECT_EQ(parallel, one_thread);
    EXPECT_EQ(parallel, serial_scf(payload));
    EXPECT_EQ(scf::decompress(parallel), payload);
  }
  // An output buffer that held a longer result is emptied first.
  std::vector<std::uint8_t> reused(3 << 20, 0xAB);
  const std::vector<std::uint8_t> small = mixed_payload(70000, 3);
  scf::compress(small, reused);
  EXPECT_EQ(reused, serial_scf(small));
}

TEST(Houdini, WritesTheEncodedBytesWhenBuffersAreReused) {
  // Written files equal encode_houdini's bytes, for a large geometry, then a small one (into
  // the buffers the large one left behind), then the large one again.
  test::TempDir dir;
  std::vector<int> counts(20000, 30);
  CurveSet big(counts);
  std::mt19937 rng(11);
  for (Vec3f& p : big.positions_for_write())
    p = Vec3f(float(rng() % 1000), float(rng() % 1000), float(rng() % 1000)) * 1e-3f;
  const Geometry large = from_curves(big);
  const Geometry small = read_text(kHairGeo);
  int i = 0;
  for (const HoudiniEncoding enc : {HoudiniEncoding::BinaryCompressed, HoudiniEncoding::Binary}) {
    for (const Geometry* g : {&large, &small, &large}) {
      const fs::path path = dir / ("out" + std::to_string(i++) +
                                   (enc == HoudiniEncoding::Binary ? ".bgeo" : ".bgeo.sc"));
      write_houdini(path, *g, enc);
      EXPECT_EQ(read_file_bytes(path), encode_houdini(*g, enc)) << path;
    }
  }
}

TEST(Houdini, WriteIsAtomic) {
  test::TempDir dir;
  const Geometry g = read_text(kHairGeo);
  write_houdini(dir / "out.bgeo.sc", g, HoudiniEncoding::BinaryCompressed);
  int files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir.path())) ++files;
  EXPECT_EQ(files, 1);
  Geometry bad = g;
  bad.points.find_for_write("P")->values_for_write<float>()[0] = NAN;
  EXPECT_THROW(write_houdini(dir / "bad.geo", bad, HoudiniEncoding::Ascii), IoError);
  EXPECT_FALSE(fs::exists(dir / "bad.geo"));
  files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir.path())) ++files;
  EXPECT_EQ(files, 1) << "a failed write left a temporary file";
}

}  // namespace
}  // namespace hair::io
