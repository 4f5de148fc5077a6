// libFuzzer target of one reader, chosen at compile time by HAIR_FUZZ_READER (tests/fuzz/
// CMakeLists.txt builds one executable per reader). Whatever the bytes, the reader returns or
// throws IoError (ParamError for parameter files); any other exception, crash or sanitizer
// report is a bug. What it accepts must survive the Houdini writers: encoded as .bgeo and read
// back, it encodes to the same bytes, and so does its ASCII .geo (unless .geo refuses it, as it
// does NaN and text that is not UTF-8, with an IoError); what the .usda and .obj writers write
// of it reads back.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "hair/io/error.h"
#include "hair/io/formats.h"
#include "hair/io/geometry.h"
#include "hair/io/houdini.h"
#include "hair/io/params_io.h"
#include "hair/io/usd.h"

namespace {

using hair::io::Geometry;
using hair::io::HoudiniEncoding;

[[noreturn]] void bug(const char* what) {
  std::fprintf(stderr, "fuzz_reader: %s\n", what);
  std::abort();
}

void check_text_writers(const Geometry& g);

void check_round_trip(const Geometry& g) {
  try {
    hair::io::validate_geometry(g, "fuzz");
  } catch (const hair::io::IoError&) {
    return;  // read, but not geometry the writers take (the readers' callers validate too)
  }
  check_text_writers(g);
  const auto bgeo = hair::io::encode_houdini(g, HoudiniEncoding::Binary, "fuzz.bgeo");
  const Geometry back = hair::io::read_houdini_bytes(bgeo, "fuzz.bgeo");
  if (hair::io::encode_houdini(back, HoudiniEncoding::Binary, "fuzz.bgeo") != bgeo)
    bug(".bgeo read back encodes to other bytes");
  std::vector<std::uint8_t> geo;
  try {
    geo = hair::io::encode_houdini(g, HoudiniEncoding::Ascii, "fuzz.geo");
  } catch (const hair::io::IoError&) {
    return;  // refused by name (NaN, text that is not UTF-8)
  }
  const Geometry from_geo = hair::io::read_houdini_bytes(geo, "fuzz.geo");
  if (hair::io::encode_houdini(from_geo, HoudiniEncoding::Binary, "fuzz.bgeo") != bgeo)
    bug(".geo read back differs from the geometry written");
}

/// What the .usda and .obj writers write must read back (tests/io/round_trip_test.cc compares
/// the values); a writer may refuse what its format cannot hold.
void check_text_writers(const Geometry& g) {
  try {
    hair::io::validate_geometry(g, "fuzz");
  } catch (const hair::io::IoError&) {
    return;
  }
  const auto read_back = [](const std::string& text, auto&& read) {
    try {
      read(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(text.data()),
                                         text.size()));
    } catch (const hair::io::IoError& e) {
      std::fprintf(stderr, "%s\n", e.what());
      bug("a file the writer wrote is refused by the reader");
    }
  };
  std::string usda;
  try {
    usda = hair::io::encode_usda(g, hair::io::UsdOptions{}, "fuzz.usda");
  } catch (const hair::io::IoError&) {
  }
  if (!usda.empty()) {
    read_back(usda, [](auto bytes) { hair::io::UsdLayer(bytes, "fuzz.usda").geometry(); });
  }
  std::string obj;
  try {
    obj = hair::io::encode_obj(g, "fuzz.obj");
  } catch (const hair::io::IoError&) {
  }
  if (!obj.empty()) read_back(obj, [](auto bytes) { hair::io::read_obj_bytes(bytes, "fuzz.obj"); });
}

void read(std::span<const std::uint8_t> bytes) {
  constexpr std::string_view reader = HAIR_FUZZ_READER;
  if (reader == "geo" || reader == "bgeo" || reader == "bgeo_sc") {
    check_round_trip(hair::io::read_houdini_bytes(bytes, "fuzz." + std::string(reader)));
  } else if (reader == "usda") {
    const hair::io::UsdLayer layer(bytes, "fuzz.usda");
    check_round_trip(layer.geometry());
    int samples = 0;
    for (const double t : layer.time_codes()) {
      if (++samples > 4) break;
      check_round_trip(layer.geometry(t));
    }
  } else if (reader == "obj") {
    check_round_trip(hair::io::read_obj_bytes(bytes, "fuzz.obj"));
  } else if (reader == "tfx") {
    check_round_trip(hair::io::read_tressfx_bytes(bytes, "fuzz.tfx"));
  } else if (reader == "tfxmesh") {
    check_round_trip(hair::io::read_tfxmesh_bytes(bytes, "fuzz.tfxmesh"));
  } else if (reader == "hair") {
    check_round_trip(hair::io::read_cyhair_bytes(bytes, "fuzz.hair"));
  } else if (reader == "pc2") {
    hair::io::read_pc2_bytes(bytes, "fuzz.pc2");
  } else if (reader == "params") {
    hair::Params params;
    hair::io::apply_params_json(
        std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()), "fuzz.json",
        params);
  } else {
    bug("unknown HAIR_FUZZ_READER");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    read(std::span<const std::uint8_t>(data, size));
  } catch (const hair::io::IoError&) {
  } catch (const hair::io::ParamError&) {
  }
  return 0;
}
