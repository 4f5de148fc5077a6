// Corrupt input never crashes, hangs or misreads: truncations and byte flips of real files end
// in a clean IoError (or, for harmless flips, a geometry that passes validation). Registered
// under the ctest label "corrupt" and run again in an AddressSanitizer build.
#include <gtest/gtest.h>

#include <random>

#include "blosc1.h"
#include "hair/io/file_util.h"
#include "hair/io/formats.h"
#include "hair/io/houdini.h"
#include "scf.h"
#include "test_data.h"

namespace hair::io {
namespace {

using Reader = std::function<void(std::span<const std::uint8_t>)>;

/// Feeds `reader` damaged copies of `bytes`; anything but success or IoError fails the test.
void hammer(const std::string& name, const std::vector<std::uint8_t>& bytes, const Reader& reader,
            std::uint32_t seed) {
  SCOPED_TRACE(name + " (seed " + std::to_string(seed) + ")");
  std::mt19937 rng(seed);
  const auto attempt = [&](std::span<const std::uint8_t> damaged, const std::string& how) {
    try {
      reader(damaged);
    } catch (const IoError&) {
      // The expected outcome for most damage.
    } catch (const std::exception& e) {
      ADD_FAILURE() << how << ": escaped as " << typeid(e).name() << ": " << e.what();
    }
  };
  // Truncations: near the start, evenly spread, and just before the end.
  std::vector<std::size_t> cuts{0, 1, 4, 5, 11, 12, 16, 31};
  for (int i = 1; i < 24; ++i) cuts.push_back(bytes.size() * i / 24);
  for (std::size_t back = 1; back <= 16; back *= 2) cuts.push_back(bytes.size() - back);
  for (const std::size_t cut : cuts) {
    if (cut >= bytes.size()) continue;
    attempt(std::span<const std::uint8_t>(bytes.data(), cut),
            "truncated at " + std::to_string(cut));
  }
  // Byte flips.
  std::uniform_int_distribution<std::size_t> where(0, bytes.size() - 1);
  std::uniform_int_distribution<int> value(1, 255);
  for (int i = 0; i < 48; ++i) {
    std::vector<std::uint8_t> damaged = bytes;
    const std::size_t at = where(rng);
    damaged[at] ^= static_cast<std::uint8_t>(value(rng));
    attempt(damaged, "byte " + std::to_string(at) + " flipped");
  }
}

Reader houdini_reader(const std::string& name) {
  return [name](std::span<const std::uint8_t> b) {
    const Geometry g = read_houdini_bytes(b, name);
    validate_geometry(g, name);
  };
}

TEST(Corrupt, HoudiniFixturesFailCleanly) {
  const char* files[] = {"spiral.1.bgeo.sc",      "edge_group_to_curve.1.bgeo.sc", "star.1.bgeo.sc",
                         "path_deform.1.bgeo.sc", "uv_unitize.1.bgeo.sc",          "wfc.1.bgeo.sc"};
  std::uint32_t seed = 1;
  for (const char* f : files) {
    const auto bytes = read_file_bytes(test::data_path(std::string("houdini/") + f));
    hammer(f, bytes, houdini_reader(f), seed++);
    // The decompressed binary JSON and its ASCII form too: there a flip hits the document itself.
    const auto binary = scf::decompress(bytes);
    hammer(std::string(f) + " (bgeo)", binary, houdini_reader(f), seed++);
    const auto ascii = encode_houdini(read_houdini_bytes(bytes, f), HoudiniEncoding::Ascii);
    hammer(std::string(f) + " (geo)", ascii, houdini_reader(f), seed++);
  }
}

TEST(Corrupt, HairFormatsFailCleanly) {
  const auto tfx = read_file_bytes(test::data_path("tressfx_ponytail/tail.tfx"));
  hammer(
      "tail.tfx", tfx, [](std::span<const std::uint8_t> b) { read_tressfx_bytes(b, "tail.tfx"); },
      101);
  const auto tfx4 =
      read_file_bytes(test::data_path("sintel/GEO-sintel_hair_emit.001-sintel_hair.tfx"));
  hammer(
      "sintel.tfx", tfx4,
      [](std::span<const std::uint8_t> b) { read_tressfx_bytes(b, "sintel.tfx"); }, 102);
  auto pc2 =
      scf::decompress(read_file_bytes(test::data_path("tressfx_bear/bear_body_walk_41f.pc2.sc")));
  pc2.resize(32 + 21481 * 12 * 2);  // keep it small: the header still claims 41 samples
  hammer(
      "walk.pc2", pc2, [](std::span<const std::uint8_t> b) { read_pc2_bytes(b, "walk.pc2"); }, 103);
}

TEST(Corrupt, BloscFramesFailCleanly) {
  // Frames of each layout the decoder reads (LZ4 split per byte of the item, LZ4 whole, zstd,
  // several internal blocks with a short last one); the damaged frame is decoded with the sizes
  // its damaged header gives, so the checks past the header are reached too.
  std::vector<float> floats(90001);
  for (std::size_t i = 0; i < floats.size(); ++i) floats[i] = 0.01f * static_cast<float>(i % 3001);
  const std::span<const std::uint8_t> src(reinterpret_cast<const std::uint8_t*>(floats.data()),
                                          floats.size() * 4);
  blosc1::Scratch scratch;
  const Reader decode = [&](std::span<const std::uint8_t> b) {
    if (b.size() < blosc1::kHeaderBytes) throw IoError("frame", "short");
    const blosc1::Header h = blosc1::read_header(b);
    if (h.frame_bytes > b.size() || h.bytes_num > (8u << 20)) throw IoError("frame", "sizes");
    std::vector<std::uint8_t> out(h.bytes_num);
    if (const char* error = blosc1::decompress(b.first(h.frame_bytes), scratch, out)) {
      throw IoError("frame", error);
    }
  };
  std::uint32_t seed = 201;
  for (const auto& [codec, item, bytes] : {std::tuple{blosc1::Codec::Lz4, 4, src.size()},
                                           std::tuple{blosc1::Codec::Lz4, 32, src.size()},
                                           std::tuple{blosc1::Codec::Zstd, 4, std::size_t{20000}},
                                           std::tuple{blosc1::Codec::Lz4, 4, std::size_t{100}}}) {
    std::vector<std::uint8_t> frame(blosc1::max_frame_bytes(bytes));
    frame.resize(blosc1::compress(src.first(bytes), static_cast<std::size_t>(item), codec, scratch,
                                  frame.data()));
    hammer("blosc frame " + std::to_string(seed), frame, decode, seed);
    // Every byte of the header and the block starts, set to values that stress the checks.
    for (std::size_t at = 0; at < std::min<std::size_t>(frame.size(), 48); ++at) {
      for (const std::uint8_t v : {0x00, 0x01, 0x10, 0x7F, 0x80, 0xFF}) {
        std::vector<std::uint8_t> damaged = frame;
        damaged[at] = v;
        try {
          decode(damaged);
        } catch (const IoError&) {
        }
      }
    }
    ++seed;
  }
}

}  // namespace
}  // namespace hair::io
