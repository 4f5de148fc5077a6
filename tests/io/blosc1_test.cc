// The blosc frame codec against libblosc1, the reference implementation of the format: what we
// write is what it writes, byte for byte, and what it writes (any level, filter, item size,
// codec) we read back, or leave to it when it is a codec we do not decode.
#include "blosc1.h"

#include <blosc.h>
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <string>
#include <vector>

namespace hair::io {
namespace {

/// `bytes` of a kind: float ramps (compress well), noise (do not), zeros, or a mix.
std::vector<std::uint8_t> make_bytes(std::size_t bytes, int kind, unsigned seed) {
  std::vector<std::uint8_t> out(bytes);
  std::mt19937 rng(seed);
  for (std::size_t i = 0; i < bytes; ++i) {
    switch (kind) {
      case 0: {
        const float f = 0.25f * static_cast<float>(i / 4 % 1000) + 1.0f;
        std::uint8_t b[4];
        std::memcpy(b, &f, 4);
        out[i] = b[i % 4];
        break;
      }
      case 1:
        out[i] = static_cast<std::uint8_t>(rng());
        break;
      case 2:
        out[i] = 0;
        break;
      default:
        out[i] =
            (i / 5000) % 2 ? static_cast<std::uint8_t>(rng()) : static_cast<std::uint8_t>(i / 7);
    }
  }
  return out;
}

const char* codec_name(blosc1::Codec codec) {
  return codec == blosc1::Codec::Zstd ? "zstd" : "lz4";
}

TEST(Blosc1, CompressesTheBytesLibbloscWrites) {
  blosc1::Scratch scratch;
  const std::vector<std::size_t> sizes = {
      0, 1, 3, 127, 128, 129, 1000, 32767, 32768, 65548, 262144, 999999, 1 << 20, (1 << 20) - 4};
  for (const blosc1::Codec codec : {blosc1::Codec::Lz4, blosc1::Codec::Zstd}) {
    for (const std::size_t item : {std::size_t{4}, std::size_t{1}, std::size_t{2}, std::size_t{3},
                                   std::size_t{8}, std::size_t{16}, std::size_t{17}}) {
      for (const std::size_t n : sizes) {
        // (zstd at level 9 is blosc's slowest setting: the large inputs with item size 4 only.)
        if (codec == blosc1::Codec::Zstd && item != 4 && n > 65548) continue;
        for (int kind = 0; kind < 4; ++kind) {
          SCOPED_TRACE(std::string(codec_name(codec)) + " item " + std::to_string(item) +
                       " bytes " + std::to_string(n) + " kind " + std::to_string(kind));
          const std::vector<std::uint8_t> src =
              make_bytes(n, kind, static_cast<unsigned>(n + kind));
          std::vector<std::uint8_t> ours(blosc1::max_frame_bytes(n));
          ours.resize(blosc1::compress(src, item, codec, scratch, ours.data()));
          std::vector<std::uint8_t> theirs(n + BLOSC_MAX_OVERHEAD);
          const int got = blosc_compress_ctx(9, BLOSC_SHUFFLE, item, n, src.data(), theirs.data(),
                                             theirs.size(), codec_name(codec), 0, 1);
          ASSERT_GT(got, 0);
          theirs.resize(static_cast<std::size_t>(got));
          ASSERT_EQ(ours, theirs);
          std::vector<std::uint8_t> back(n);
          EXPECT_EQ(blosc1::decompress(ours, scratch, back), nullptr);
          EXPECT_EQ(back, src);
        }
      }
    }
  }
}

TEST(Blosc1, DecompressesWhatLibbloscWritesAtAnySetting) {
  blosc1::Scratch scratch;
  int decoded_here = 0;
  int left_to_libblosc = 0;
  for (const char* codec : {"lz4", "lz4hc", "zstd", "blosclz", "zlib"}) {
    for (const int shuffle : {BLOSC_NOSHUFFLE, BLOSC_SHUFFLE, BLOSC_BITSHUFFLE}) {
      for (const int level : {0, 1, 3, 5, 9}) {
        for (const std::size_t item : {std::size_t{1}, std::size_t{2}, std::size_t{4},
                                       std::size_t{8}, std::size_t{16}, std::size_t{17}}) {
          for (const std::size_t n :
               {std::size_t{100}, std::size_t{5000}, std::size_t{70001}, std::size_t{300000}}) {
            if (std::string(codec) == "zstd" && level == 9 && n > 5000) continue;  // slow
            SCOPED_TRACE(std::string(codec) + " shuffle " + std::to_string(shuffle) + " level " +
                         std::to_string(level) + " item " + std::to_string(item) + " bytes " +
                         std::to_string(n));
            const std::vector<std::uint8_t> src = make_bytes(n, 3, static_cast<unsigned>(n));
            std::vector<std::uint8_t> frame(n + BLOSC_MAX_OVERHEAD);
            const int got = blosc_compress_ctx(level, shuffle, item, n, src.data(), frame.data(),
                                               frame.size(), codec, 0, 1);
            ASSERT_GT(got, 0);
            frame.resize(static_cast<std::size_t>(got));
            const blosc1::Header header = blosc1::read_header(frame);
            EXPECT_EQ(header.bytes_num, n);
            EXPECT_EQ(header.frame_bytes, frame.size());
            const bool ours = blosc1::is_decoded_here(header);
            // Ours: stored-whole frames, and LZ4 / zstd unless bit-shuffled.
            const bool expect_ours =
                (header.flags & 0x02) ||
                ((std::string(codec).starts_with("lz4") || std::string(codec) == "zstd") &&
                 shuffle != BLOSC_BITSHUFFLE);
            EXPECT_EQ(ours, expect_ours);
            if (!ours) {
              ++left_to_libblosc;
              continue;
            }
            ++decoded_here;
            std::vector<std::uint8_t> back(n, 0xEE);
            EXPECT_EQ(blosc1::decompress(frame, scratch, back), nullptr);
            EXPECT_EQ(back, src);
          }
        }
      }
    }
  }
  EXPECT_GT(decoded_here, 500);
  EXPECT_GT(left_to_libblosc, 100);
}

TEST(Blosc1, RefusesFramesWhoseSizesDisagree) {
  const std::vector<std::uint8_t> src = make_bytes(300000, 0, 1);
  std::vector<std::uint8_t> frame(blosc1::max_frame_bytes(src.size()));
  blosc1::Scratch scratch;
  frame.resize(blosc1::compress(src, 4, blosc1::Codec::Lz4, scratch, frame.data()));
  std::vector<std::uint8_t> out(src.size());
  const auto with = [&](std::size_t at, std::uint32_t value) {
    std::vector<std::uint8_t> bad = frame;
    std::memcpy(bad.data() + at, &value, 4);
    return bad;
  };
  // Header sizes, a block start and a stream size pointing outside the frame.
  EXPECT_STREQ(blosc1::decompress(std::span(frame).first(frame.size() - 1), scratch, out),
               "its header gives another compressed size");
  EXPECT_STREQ(blosc1::decompress(frame, scratch, std::span(out).first(out.size() - 1)),
               "its header gives another uncompressed size");
  EXPECT_STREQ(blosc1::decompress(with(8, 0), scratch, out), "bad internal block size");
  EXPECT_STREQ(blosc1::decompress(with(8, 400000), scratch, out), "bad internal block size");
  EXPECT_STREQ(blosc1::decompress(with(8, 4), scratch, out), "block starts run past the frame");
  EXPECT_STREQ(blosc1::decompress(with(16, static_cast<std::uint32_t>(frame.size())), scratch, out),
               "a block starts outside the frame");
  const std::uint32_t first_stream =
      static_cast<std::uint32_t>(frame[16]) | static_cast<std::uint32_t>(frame[17]) << 8;
  EXPECT_STREQ(blosc1::decompress(with(first_stream, 0x7FFFFFFF), scratch, out),
               "a stream runs past the frame");
  EXPECT_STREQ(blosc1::decompress(with(first_stream, 40), scratch, out), "corrupt LZ4 stream");
  std::vector<std::uint8_t> version = frame;
  version[0] = 3;
  EXPECT_STREQ(blosc1::decompress(version, scratch, out), "not blosc format version 2");
}

}  // namespace
}  // namespace hair::io
