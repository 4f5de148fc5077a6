#include "blosc1.h"

#include <lz4.h>
#include <zstd.h>
#include <zstd_errors.h>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <algorithm>
#include <cstring>
#include <limits>
#include <memory>
#include <new>
#include <vector>

namespace hair::io::blosc1 {
namespace {

// Header fields and flags of the format (blosc 1.x, format version 2).
constexpr std::uint8_t kFormatVersion = 2;
constexpr std::uint8_t kCodecVersion = 1;
constexpr std::uint8_t kShuffle = 0x01;
constexpr std::uint8_t kStoredWhole = 0x02;
constexpr std::uint8_t kBitShuffle = 0x04;
constexpr std::uint8_t kReserved = 0x08;
constexpr std::uint8_t kDontSplit = 0x10;
constexpr int kCodecShift = 5;
constexpr std::uint8_t kLz4Format = 1;
constexpr std::uint8_t kZstdFormat = 4;

constexpr std::size_t kMinCompressed = 128;  ///< smaller inputs are stored whole
constexpr std::size_t kMaxSplits = 16;       ///< items up to this size may be split
constexpr std::size_t kMaxItemBytes = 255;
constexpr std::size_t kMaxBytes = std::numeric_limits<std::int32_t>::max() - kHeaderBytes;
constexpr std::size_t kMaxBlockBytes =
    (std::numeric_limits<std::int32_t>::max() - kMaxItemBytes * 4) / 3;

std::uint32_t read_le32(const std::uint8_t* p) {
  return std::uint32_t{p[0]} | std::uint32_t{p[1]} << 8 | std::uint32_t{p[2]} << 16 |
         std::uint32_t{p[3]} << 24;
}

void write_le32(std::uint8_t* p, std::size_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}

/// Whether a block is compressed as one stream per byte of the item (the rule both sides
/// apply; zstd blocks are never split).
bool splits(Codec codec, std::size_t item_bytes, std::size_t block_bytes) {
  return codec != Codec::Zstd && item_bytes <= kMaxSplits && block_bytes / item_bytes >= 128;
}

/// The internal block size blosc picks at compression level 9.
std::size_t block_bytes_for(Codec codec, std::size_t item_bytes, std::size_t bytes_num) {
  if (bytes_num < item_bytes) return 1;
  std::size_t block = bytes_num;
  if (bytes_num >= 32 * 1024) {
    // 32 KiB (the L1 size blosc assumes) x 8 at level 9; x 4 for the high-ratio codec.
    block = 32 * 1024 * 8;
    if (codec == Codec::Zstd) block *= 4;
  }
  if (splits(codec, item_bytes, block)) {
    block = std::clamp<std::size_t>(std::min<std::size_t>(block, 1 << 18) * item_bytes, 1 << 16,
                                    1 << 20);
  }
  block = std::min(block, bytes_num);
  if (block > item_bytes) block = block / item_bytes * item_bytes;
  return block;
}

/// Byte j of every item, then byte j + 1: `bytes` of `src` into `r_dst`; a tail shorter than
/// an item is copied as it is.
void shuffle(std::size_t item_bytes, std::size_t bytes, const std::uint8_t* src,
             std::uint8_t* r_dst) {
  const std::size_t items = bytes / item_bytes;
  if (item_bytes == 4) {
    // The common case (floats and ints): 16 items at a time as a 16 x 4 byte transpose.
    std::uint8_t* const d0 = r_dst;
    std::uint8_t* const d1 = r_dst + items;
    std::uint8_t* const d2 = r_dst + 2 * items;
    std::uint8_t* const d3 = r_dst + 3 * items;
    std::size_t i = 0;
#if defined(__SSE2__)
    for (; i + 16 <= items; i += 16) {
      const auto* in = reinterpret_cast<const __m128i*>(src + 4 * i);
      const __m128i a0 = _mm_loadu_si128(in), a1 = _mm_loadu_si128(in + 1);
      const __m128i a2 = _mm_loadu_si128(in + 2), a3 = _mm_loadu_si128(in + 3);
      // Interleaving bytes three times leaves byte j of items 0-7 in one half of a register;
      // the fourth step joins the halves of items 0-7 and 8-15.
      const __m128i b0 = _mm_unpacklo_epi8(a0, a1), b1 = _mm_unpackhi_epi8(a0, a1);
      const __m128i b2 = _mm_unpacklo_epi8(a2, a3), b3 = _mm_unpackhi_epi8(a2, a3);
      const __m128i c0 = _mm_unpacklo_epi8(b0, b1), c1 = _mm_unpackhi_epi8(b0, b1);
      const __m128i c2 = _mm_unpacklo_epi8(b2, b3), c3 = _mm_unpackhi_epi8(b2, b3);
      const __m128i e0 = _mm_unpacklo_epi8(c0, c1), e1 = _mm_unpackhi_epi8(c0, c1);
      const __m128i e2 = _mm_unpacklo_epi8(c2, c3), e3 = _mm_unpackhi_epi8(c2, c3);
      _mm_storeu_si128(reinterpret_cast<__m128i*>(d0 + i), _mm_unpacklo_epi64(e0, e2));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(d1 + i), _mm_unpackhi_epi64(e0, e2));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(d2 + i), _mm_unpacklo_epi64(e1, e3));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(d3 + i), _mm_unpackhi_epi64(e1, e3));
    }
#endif
    for (; i < items; ++i) {
      d0[i] = src[4 * i];
      d1[i] = src[4 * i + 1];
      d2[i] = src[4 * i + 2];
      d3[i] = src[4 * i + 3];
    }
  } else {
    for (std::size_t j = 0; j < item_bytes; ++j) {
      for (std::size_t i = 0; i < items; ++i) r_dst[j * items + i] = src[i * item_bytes + j];
    }
  }
  const std::size_t tail = items * item_bytes;
  std::memcpy(r_dst + tail, src + tail, bytes - tail);
}

/// The inverse of `shuffle`.
void unshuffle(std::size_t item_bytes, std::size_t bytes, const std::uint8_t* src,
               std::uint8_t* r_dst) {
  const std::size_t items = bytes / item_bytes;
  if (item_bytes == 4) {
    const std::uint8_t* const s0 = src;
    const std::uint8_t* const s1 = src + items;
    const std::uint8_t* const s2 = src + 2 * items;
    const std::uint8_t* const s3 = src + 3 * items;
    std::size_t i = 0;
#if defined(__SSE2__)
    for (; i + 16 <= items; i += 16) {
      const __m128i b0 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(s0 + i));
      const __m128i b1 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(s1 + i));
      const __m128i b2 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(s2 + i));
      const __m128i b3 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(s3 + i));
      // Bytes 0 and 1, and 2 and 3, of each item side by side, then the pairs joined.
      const __m128i lo01 = _mm_unpacklo_epi8(b0, b1), hi01 = _mm_unpackhi_epi8(b0, b1);
      const __m128i lo23 = _mm_unpacklo_epi8(b2, b3), hi23 = _mm_unpackhi_epi8(b2, b3);
      auto* out = reinterpret_cast<__m128i*>(r_dst + 4 * i);
      _mm_storeu_si128(out, _mm_unpacklo_epi16(lo01, lo23));
      _mm_storeu_si128(out + 1, _mm_unpackhi_epi16(lo01, lo23));
      _mm_storeu_si128(out + 2, _mm_unpacklo_epi16(hi01, hi23));
      _mm_storeu_si128(out + 3, _mm_unpackhi_epi16(hi01, hi23));
    }
#endif
    for (; i < items; ++i) {
      r_dst[4 * i] = s0[i];
      r_dst[4 * i + 1] = s1[i];
      r_dst[4 * i + 2] = s2[i];
      r_dst[4 * i + 3] = s3[i];
    }
  } else {
    for (std::size_t i = 0; i < items; ++i) {
      for (std::size_t j = 0; j < item_bytes; ++j) r_dst[i * item_bytes + j] = src[j * items + i];
    }
  }
  const std::size_t tail = items * item_bytes;
  std::memcpy(r_dst + tail, src + tail, bytes - tail);
}

}  // namespace

Scratch::~Scratch() {
  ZSTD_freeCCtx(zstd_compress_);
  ZSTD_freeDCtx(zstd_decompress_);
}

std::uint8_t* Scratch::block(std::size_t bytes) {
  if (block_.size() < bytes) block_.resize(bytes);
  return block_.data();
}

void* Scratch::lz4_state() {
  if (!lz4_state_) lz4_state_ = std::make_unique<char[]>(LZ4_sizeofState());
  return lz4_state_.get();
}

ZSTD_CCtx* Scratch::zstd_compress() {
  if (zstd_compress_ == nullptr && (zstd_compress_ = ZSTD_createCCtx()) == nullptr) {
    throw std::bad_alloc();
  }
  return zstd_compress_;
}

ZSTD_DCtx* Scratch::zstd_decompress() {
  if (zstd_decompress_ == nullptr && (zstd_decompress_ = ZSTD_createDCtx()) == nullptr) {
    throw std::bad_alloc();
  }
  return zstd_decompress_;
}

namespace {

/// zstd's result as a size, or a throw when it ran out of memory; other errors are 0.
std::size_t zstd_size(std::size_t result) {
  if (!ZSTD_isError(result)) return result;
  if (ZSTD_getErrorCode(result) == ZSTD_error_memory_allocation) throw std::bad_alloc();
  return 0;
}

/// Compresses one stream of `n` bytes into at most `capacity` bytes; 0 when it does not fit.
std::size_t compress_stream(Codec codec, Scratch& scratch, const std::uint8_t* src, std::size_t n,
                            std::uint8_t* dst, std::size_t capacity) {
  if (codec == Codec::Zstd) {
    return zstd_size(
        ZSTD_compressCCtx(scratch.zstd_compress(), dst, capacity, src, n, ZSTD_maxCLevel()));
  }
  // (Acceleration 1 is blosc's for level 9.)
  const int got = LZ4_compress_fast_extState(
      scratch.lz4_state(), reinterpret_cast<const char*>(src), reinterpret_cast<char*>(dst),
      static_cast<int>(n), static_cast<int>(capacity), 1);
  return got > 0 ? static_cast<std::size_t>(got) : 0;
}

/// Compresses one internal block at `r_frame + at` (the frame holds at most `frame_capacity`
/// bytes); returns the bytes written, or 0 when the block does not fit.
std::size_t compress_block(Codec codec, Scratch& scratch, std::size_t item_bytes, bool split,
                           const std::uint8_t* src, std::size_t bytes, std::uint8_t* r_frame,
                           std::size_t at, std::size_t frame_capacity) {
  const std::uint8_t* shuffled = src;
  if (item_bytes > 1) {
    std::uint8_t* const tmp = scratch.block(bytes);
    shuffle(item_bytes, bytes, src, tmp);
    shuffled = tmp;
  }
  const std::size_t streams = split ? item_bytes : 1;
  const std::size_t stream_bytes = bytes / streams;
  const std::size_t begin = at;
  for (std::size_t j = 0; j < streams; ++j) {
    const std::size_t size_at = at;
    at += 4;
    if (at >= frame_capacity) return 0;
    const std::size_t capacity = std::min(stream_bytes, frame_capacity - at);
    const std::uint8_t* const stream = shuffled + j * stream_bytes;
    std::size_t got = compress_stream(codec, scratch, stream, stream_bytes, r_frame + at, capacity);
    if (got == 0 || got == stream_bytes) {
      // Stored raw (a size equal to the stream's says so).
      if (at + stream_bytes > frame_capacity) return 0;
      std::memcpy(r_frame + at, stream, stream_bytes);
      got = stream_bytes;
    }
    write_le32(r_frame + size_at, got);
    at += got;
  }
  return at - begin;
}

}  // namespace

std::size_t compress(std::span<const std::uint8_t> src, std::size_t item_bytes, Codec codec,
                     Scratch& scratch, std::uint8_t* r_frame) {
  const std::size_t n = src.size();
  if (n > kMaxBytes) throw std::length_error("blosc frame input over 2 GiB");
  if (item_bytes == 0 || item_bytes > kMaxItemBytes) item_bytes = 1;
  const std::size_t block = block_bytes_for(codec, item_bytes, n);
  const std::size_t blocks = n / block + (n % block != 0 ? 1 : 0);
  const std::size_t capacity = max_frame_bytes(n);
  const bool split = splits(codec, item_bytes, block);

  std::uint8_t flags = kShuffle;
  if (!split) flags |= kDontSplit;
  flags |=
      static_cast<std::uint8_t>((codec == Codec::Zstd ? kZstdFormat : kLz4Format) << kCodecShift);
  r_frame[0] = kFormatVersion;
  r_frame[1] = kCodecVersion;
  r_frame[3] = static_cast<std::uint8_t>(item_bytes);
  write_le32(r_frame + 4, n);
  write_le32(r_frame + 8, block);

  std::size_t size = 0;
  if (n >= kMinCompressed) {
    size = kHeaderBytes + 4 * blocks;
    for (std::size_t b = 0; b < blocks && size != 0; ++b) {
      write_le32(r_frame + kHeaderBytes + 4 * b, size);
      const std::size_t begin = b * block;
      const bool leftover = b + 1 == blocks && n % block != 0;
      const std::size_t bytes = leftover ? n % block : block;
      const std::size_t got = compress_block(codec, scratch, item_bytes, split && !leftover,
                                             src.data() + begin, bytes, r_frame, size, capacity);
      size = got == 0 ? 0 : size + got;
    }
  }
  if (size == 0) {
    // Too small or incompressible: stored whole.
    flags |= kStoredWhole;
    if (n != 0) std::memcpy(r_frame + kHeaderBytes, src.data(), n);
    size = kHeaderBytes + n;
  }
  r_frame[2] = flags;
  write_le32(r_frame + 12, size);
  return size;
}

Header read_header(std::span<const std::uint8_t> bytes) {
  Header h;
  h.version = bytes[0];
  h.flags = bytes[2];
  h.item_bytes = bytes[3];
  h.bytes_num = read_le32(bytes.data() + 4);
  h.block_bytes = read_le32(bytes.data() + 8);
  h.frame_bytes = read_le32(bytes.data() + 12);
  return h;
}

bool is_decoded_here(const Header& header) {
  if (header.flags & kStoredWhole) return true;
  const int format = header.flags >> kCodecShift;
  const bool shuffled = (header.flags & kShuffle) && header.item_bytes > 1;
  const bool bit_shuffled = (header.flags & kBitShuffle) && header.block_bytes >= header.item_bytes;
  return (format == kLz4Format || format == kZstdFormat) && (shuffled || !bit_shuffled);
}

const char* decompress(std::span<const std::uint8_t> frame, Scratch& scratch,
                       std::span<std::uint8_t> r_out) {
  if (frame.size() < kHeaderBytes) return "shorter than a blosc header";
  const Header h = read_header(frame);
  if (h.frame_bytes != frame.size()) return "its header gives another compressed size";
  if (h.bytes_num != r_out.size()) return "its header gives another uncompressed size";
  if (h.bytes_num > kMaxBytes) return "it claims over 2 GiB";
  if (h.bytes_num == 0) return nullptr;
  if (h.version != kFormatVersion) return "not blosc format version 2";
  if (h.flags & kReserved) return "flags blosc 1 does not define";
  if (h.item_bytes == 0) return "item size 0";
  if (h.block_bytes == 0 || h.block_bytes > h.bytes_num || h.block_bytes > kMaxBlockBytes) {
    return "bad internal block size";
  }
  if (h.flags & kStoredWhole) {
    if (frame.size() != kHeaderBytes + h.bytes_num) return "stored whole but sizes disagree";
    std::memcpy(r_out.data(), frame.data() + kHeaderBytes, h.bytes_num);
    return nullptr;
  }
  if (!is_decoded_here(h)) return "a codec or filter decoded elsewhere";
  const Codec codec = (h.flags >> kCodecShift) == kZstdFormat ? Codec::Zstd : Codec::Lz4;
  const std::size_t blocks = h.bytes_num / h.block_bytes + (h.bytes_num % h.block_bytes ? 1 : 0);
  if (blocks > (frame.size() - kHeaderBytes) / 4) return "block starts run past the frame";
  const bool shuffled = (h.flags & kShuffle) && h.item_bytes > 1;
  // Split as blosc reads it: by the flag, and only where the compressor could have split.
  const bool split =
      !(h.flags & kDontSplit) && h.item_bytes <= kMaxSplits && h.block_bytes / h.item_bytes >= 128;
  std::uint8_t* const tmp = shuffled ? scratch.block(h.block_bytes) : nullptr;
  for (std::size_t b = 0; b < blocks; ++b) {
    const bool leftover = b + 1 == blocks && h.bytes_num % h.block_bytes != 0;
    const std::size_t bytes = leftover ? h.bytes_num % h.block_bytes : h.block_bytes;
    std::uint8_t* const dest = r_out.data() + b * h.block_bytes;
    std::uint8_t* const streams_out = shuffled ? tmp : dest;
    const std::size_t streams = split && !leftover ? h.item_bytes : 1;
    const std::size_t stream_bytes = bytes / streams;
    std::size_t at = read_le32(frame.data() + kHeaderBytes + 4 * b);
    for (std::size_t j = 0; j < streams; ++j) {
      if (at < kHeaderBytes || at > frame.size() - 4) return "a block starts outside the frame";
      const std::size_t csize = read_le32(frame.data() + at);
      at += 4;
      if (csize > frame.size() - at) return "a stream runs past the frame";
      const std::uint8_t* const src = frame.data() + at;
      std::uint8_t* const out = streams_out + j * stream_bytes;
      if (csize == stream_bytes) {
        std::memcpy(out, src, stream_bytes);
      } else if (codec == Codec::Zstd) {
        if (zstd_size(ZSTD_decompressDCtx(scratch.zstd_decompress(), out, stream_bytes, src,
                                          csize)) != stream_bytes) {
          return "corrupt zstd stream";
        }
      } else {
        const int got =
            LZ4_decompress_safe(reinterpret_cast<const char*>(src), reinterpret_cast<char*>(out),
                                static_cast<int>(csize), static_cast<int>(stream_bytes));
        if (got < 0 || static_cast<std::size_t>(got) != stream_bytes) return "corrupt LZ4 stream";
      }
      at += csize;
    }
    if (shuffled) unshuffle(h.item_bytes, bytes, tmp, dest);
  }
  return nullptr;
}

}  // namespace hair::io::blosc1
