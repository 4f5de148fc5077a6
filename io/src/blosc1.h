// Private to hair::io: one blosc 1.x frame (the unit an .sc container stores per block),
// encoded and decoded here over liblz4 and libzstd.
//
// The frame: a 16-byte header (format version, codec version, flags, type size, then the
// little-endian uncompressed size, internal block size and frame size), the start offset of
// every internal block, and the blocks. Each block is byte-shuffled (byte j of every item, then
// byte j + 1, ...) and compressed as one stream, or, when the flags allow a split, as one stream
// per byte of the item; each stream is its compressed size then its bytes, stored raw when that
// size equals the stream's own. Frames too small or incompressible are stored whole ("memcpyed").
//
// libblosc1 does the same but allocates its scratch without checking the result, so out of
// memory it crashes; here every allocation is ours and fails as std::bad_alloc.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

struct ZSTD_CCtx_s;
struct ZSTD_DCtx_s;

namespace hair::io::blosc1 {

constexpr std::size_t kHeaderBytes = 16;

/// The codecs encoded here. Houdini writes LZ4.
enum class Codec { Lz4, Zstd };

/// The memory one call works in: a shuffled block and the codecs' states, allocated on first
/// use (a failure is std::bad_alloc) and kept for the next call. One call at a time.
class Scratch {
 public:
  Scratch() = default;
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;
  ~Scratch();

  std::uint8_t* block(std::size_t bytes);
  void* lz4_state();
  ZSTD_CCtx_s* zstd_compress();
  ZSTD_DCtx_s* zstd_decompress();

 private:
  std::vector<std::uint8_t> block_;
  std::unique_ptr<char[]> lz4_state_;
  ZSTD_CCtx_s* zstd_compress_ = nullptr;
  ZSTD_DCtx_s* zstd_decompress_ = nullptr;
};

/// The most `compress` writes for `bytes_num` input bytes.
constexpr std::size_t max_frame_bytes(std::size_t bytes_num) { return bytes_num + kHeaderBytes; }

/// Compresses `src` into `r_frame` (at least max_frame_bytes(src.size()) bytes) with byte shuffle
/// for items of `item_bytes` and compression level 9, the bytes libblosc1's
/// blosc_compress_ctx(9, BLOSC_SHUFFLE, item_bytes, ...) writes; returns the frame's size.
/// `src` is at most 2^31 - 17 bytes.
std::size_t compress(std::span<const std::uint8_t> src, std::size_t item_bytes, Codec codec,
                     Scratch& scratch, std::uint8_t* r_frame);

/// What a frame's header says.
struct Header {
  std::uint8_t version = 0;
  std::uint8_t flags = 0;
  std::size_t item_bytes = 0;
  std::size_t bytes_num = 0;    ///< uncompressed
  std::size_t block_bytes = 0;  ///< internal block size
  std::size_t frame_bytes = 0;  ///< compressed, header included
};

/// The header of the frame at the start of `bytes` (at least kHeaderBytes of them).
Header read_header(std::span<const std::uint8_t> bytes);

/// Whether `decompress` decodes this frame itself: stored whole, or LZ4 / zstd with byte shuffle
/// or none. Others (blosclz, snappy, zlib, bit shuffle) are left to libblosc1.
bool is_decoded_here(const Header& header);

/// Decompresses the frame `frame` (exactly its header's frame size) into `r_out` (exactly its
/// uncompressed size). Returns nullptr, or what is wrong with the frame (every size and offset
/// is checked before it is used). Throws std::bad_alloc when its scratch cannot be allocated.
const char* decompress(std::span<const std::uint8_t> frame, Scratch& scratch,
                       std::span<std::uint8_t> r_out);

}  // namespace hair::io::blosc1
