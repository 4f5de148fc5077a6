// Writes the fuzz targets' seed inputs: `fuzz_seeds DATA_DIR OUT_DIR` fills OUT_DIR/<reader>/
// with small real files from DATA_DIR (Houdini fixtures, TressFX) and the files hairdeform's
// own writers make of them (.geo, .bgeo, .bgeo.sc, .usda, .obj), plus small cyHair, PC2,
// .tfxmesh and parameter files written here. Seeds stay under 100 KB so the fuzzers run fast.
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "hair/io/error.h"
#include "hair/io/file_util.h"
#include "hair/io/formats.h"
#include "hair/io/houdini.h"
#include "hair/io/params_io.h"

namespace fs = std::filesystem;

namespace {

void put(const fs::path& dir, const std::string& name, const void* data, std::size_t size) {
  fs::create_directories(dir);
  std::ofstream(dir / name, std::ios::binary)
      .write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
}
void put(const fs::path& dir, const std::string& name, const std::string& text) {
  put(dir, name, text.data(), text.size());
}

template <class T>
void append(std::vector<char>& out, T value) {
  const char* p = reinterpret_cast<const char*>(&value);
  out.insert(out.end(), p, p + sizeof(T));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: fuzz_seeds DATA_DIR OUT_DIR\n");
    return 2;
  }
  const fs::path data = argv[1], out = argv[2];
  constexpr std::uintmax_t kMaxSeed = 100000;
  int written = 0;
  // Houdini fixtures: as they are, and through every writer that takes them.
  for (const auto& entry : fs::directory_iterator(data / "houdini")) {
    const fs::path& src = entry.path();
    if (!src.string().ends_with(".bgeo.sc") || fs::file_size(src) > 8000) continue;
    const std::string stem = src.filename().string().substr(0, src.filename().string().find('.'));
    try {
      const hair::io::Geometry g = hair::io::read_houdini(src);
      fs::create_directories(out / "bgeo_sc");
      fs::copy_file(src, out / "bgeo_sc" / (stem + ".bgeo.sc"),
                    fs::copy_options::overwrite_existing);
      for (const auto& [reader, suffix] :
           {std::pair{"geo", ".geo"}, {"bgeo", ".bgeo"}, {"usda", ".usda"}, {"obj", ".obj"}}) {
        const fs::path seed = out / reader / (stem + suffix);
        fs::create_directories(seed.parent_path());
        try {
          hair::io::write_geometry(seed, g);
          if (fs::file_size(seed) > kMaxSeed) fs::remove(seed);
        } catch (const hair::io::IoError&) {
          // This writer does not take this geometry (e.g. polygons into .usda curves).
        }
      }
      ++written;
    } catch (const hair::io::IoError&) {
      // A fixture holding a primitive type hairdeform does not read.
    }
  }
  // TressFX strands: the first 8 strands of a real file (its header patched to say so, the
  // offsets of the data after the positions cleared), small enough to fuzz fast.
  {
    std::vector<std::uint8_t> tfx =
        hair::io::read_file_bytes(data / "tressfx_ponytail" / "tail.tfx");
    float version = 0;
    std::uint32_t per_strand = 0, positions_at = 144;
    std::memcpy(&version, tfx.data(), 4);
    std::memcpy(&per_strand, tfx.data() + 8, 4);
    const bool v4 = version == 4.0f;
    if (v4) std::memcpy(&positions_at, tfx.data() + 12, 4);
    const std::uint32_t strands = 8;
    std::memcpy(tfx.data() + 4, &strands, 4);
    if (v4) std::memset(tfx.data() + 16, 0, 16);
    tfx.resize(positions_at + std::size_t{strands} * per_strand * (v4 ? 16 : 12));
    put(out / "tfx", "tail8.tfx", tfx.data(), tfx.size());
  }
  // A .tfxmesh with two bones, four vertices and two triangles, as TressFX's exporter lays it out.
  put(out / "tfxmesh", "quad.tfxmesh",
      "# TressFX collision mesh\nnumOfBones 2\n# bone index, bone name\n0 root\n1 head\n"
      "numOfVertices 4\n# vertex index, position, normal, joints, weights\n"
      "0 0 0 0 0 0 1 0 1 0 0 0.75 0.25 0 0\n1 1 0 0 0 0 1 0 1 0 0 0.5 0.5 0 0\n"
      "2 1 1 0 0 0 1 1 0 0 0 1 0 0 0\n3 0 1 0 0 0 1 1 1 0 0 0.5 0.5 0 0\n"
      "numOfTriangles 2\n# triangle index, vertex indices\n0 0 1 2\n1 0 2 3\n");
  // cyHair: six strands with segment counts, points, thickness and colour (flags 1|2|4|16).
  {
    std::vector<char> b(128, 0);
    std::memcpy(b.data(), "HAIR", 4);
    const std::uint32_t strands = 6, segments = 3;
    std::vector<std::uint16_t> counts;
    std::uint32_t points = 0;
    for (std::uint32_t s = 0; s < strands; ++s) {
      counts.push_back(std::uint16_t(segments + s % 2));
      points += counts.back() + 1u;
    }
    const std::uint32_t header[4] = {strands, points, 1u | 2u | 4u | 16u, segments};
    std::memcpy(b.data() + 4, header, sizeof(header));
    const float defaults[4] = {0.1f, 1.0f, 0.0f, 1.0f};
    std::memcpy(b.data() + 20, defaults, sizeof(defaults));
    for (const std::uint16_t c : counts) append(b, c);
    for (std::uint32_t i = 0; i < 3 * points; ++i) append(b, 0.1f * float(i));
    for (std::uint32_t i = 0; i < points; ++i) append(b, 0.05f);
    for (std::uint32_t i = 0; i < 3 * points; ++i) append(b, 0.5f);
    put(out / "hair", "six.hair", b.data(), b.size());
  }
  // PC2: 20 points, 4 samples.
  {
    std::vector<char> b(12);
    std::memcpy(b.data(), "POINTCACHE2\0", 12);
    append(b, std::int32_t{1});
    append(b, std::int32_t{20});
    append(b, 1.0f);
    append(b, 1.0f);
    append(b, std::int32_t{4});
    for (int i = 0; i < 3 * 20 * 4; ++i) append(b, 0.01f * float(i));
    put(out / "pc2", "cache.pc2", b.data(), b.size());
  }
  // Parameter files: every key with its default, and a few set.
  put(out / "params", "defaults.json", hair::io::params_to_json(hair::Params{}));
  put(out / "params", "some.json",
      "{\"mode\": \"swing_pinned\", \"debug_ids\": [1, 2, 3], \"radius\": 0.5}\n");
  std::printf("fuzz_seeds: %d Houdini fixtures and their conversions, and the other seeds, in %s\n",
              written, out.c_str());
  return 0;
}
