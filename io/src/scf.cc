#include "scf.h"

#include <blosc.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <mutex>
#include <new>
#include <stdexcept>

namespace hair::io::scf {
namespace {

constexpr char kHeader[4] = {'s', 'c', 'f', '1'};
constexpr char kFooter[4] = {'1', 'f', 'c', 's'};
constexpr std::size_t kBlockSize = 1 << 20;
constexpr std::size_t kBloscHeader = 16;
/// The largest ratio of uncompressed to compressed bytes a file may claim.
constexpr std::uint64_t kMaxRatio = 4096;

std::uint64_t read_be64(const std::uint8_t* p) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v = (v << 8) | p[i];
  return v;
}

void append_be64(std::vector<std::uint8_t>& out, std::uint64_t v) {
  for (int i = 7; i >= 0; --i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}

[[noreturn]] void fail(std::size_t offset, const std::string& what) {
  throw std::runtime_error("byte " + std::to_string(offset) + ": " + what);
}

/// Memory held for blosc's scratch. blosc 1.x compresses and decompresses through scratch it
/// allocates itself (a block and a shuffled block, about twice the block size) and does not check
/// that the allocation succeeded: out of memory it crashes inside LZ4. So the same amount is held
/// here for every call that may run at once, allocated before the first: a failure is a
/// std::bad_alloc the caller reports. Each call hands its share back to the allocator just
/// before blosc asks for the same size (glibc gives the same chunk back, or maps the same size
/// again) and takes it again afterwards; with each share held all the time it is not running,
/// calls in parallel cannot take one another's memory. (Another thread's allocation can still
/// take it in that instant: docs/DECISIONS.md, "Out of memory".)
class BloscScratch {
 public:
  BloscScratch(std::size_t bytes, std::size_t calls_at_once) : bytes_(bytes) {
    for (std::size_t i = 0; i < calls_at_once; ++i) give_back(take_new());
  }
  BloscScratch(const BloscScratch&) = delete;
  BloscScratch& operator=(const BloscScratch&) = delete;
  ~BloscScratch() {
    for (void* share : free_) std::free(share);
  }

  /// Runs fn (one blosc call) with a share released for it.
  template <class Fn>
  int run(Fn&& fn) {
    std::free(take());
    const int result = fn();
    give_back(take_new());
    return result;
  }

 private:
  void* take_new() const {
    void* share = std::malloc(bytes_);
    if (share == nullptr) throw std::bad_alloc();
    return share;
  }
  /// A held share, or a new one when more calls run at once than were planned.
  void* take() {
    {
      const std::lock_guard lock(mutex_);
      if (!free_.empty()) {
        void* share = free_.back();
        free_.pop_back();
        return share;
      }
    }
    return take_new();
  }
  void give_back(void* share) {
    const std::lock_guard lock(mutex_);
    free_.push_back(share);
  }

  std::size_t bytes_;
  std::mutex mutex_;
  std::vector<void*> free_;
};

/// blosc's scratch for a block of `block_size` bytes of `typesize`-byte items (as serial_blosc
/// allocates it, with room for the alignment).
std::size_t blosc_scratch_bytes(std::size_t block_size, std::size_t typesize) {
  return 2 * block_size + 4 * typesize + 64;
}

}  // namespace

bool is_scf(std::span<const std::uint8_t> bytes) {
  return bytes.size() >= 4 && std::memcmp(bytes.data(), kHeader, 4) == 0;
}

std::vector<std::uint8_t> decompress(std::span<const std::uint8_t> bytes) {
  const std::size_t size = bytes.size();
  if (size < 12 + 12) fail(size, "file too short for a .sc container (truncated?)");
  if (!is_scf(bytes)) fail(0, "missing scf1 header");
  if (std::memcmp(bytes.data() + size - 4, kFooter, 4) != 0) {
    fail(size - 4, "missing 1fcs footer (file truncated?)");
  }
  const std::uint64_t meta_len = read_be64(bytes.data() + 4);
  const std::uint64_t index_len = read_be64(bytes.data() + size - 12);
  if (meta_len > size || index_len > size || 12 + meta_len + index_len + 12 > size) {
    fail(4, "container header and index lengths exceed the file size");
  }
  if (index_len % 8 != 0 || index_len < 16) fail(size - 12, "bad block index length");
  const std::size_t body_begin = 12 + meta_len;
  const std::size_t index_begin = size - 12 - index_len;
  const std::size_t entries = index_len / 8;
  std::vector<std::uint64_t> index(entries);
  for (std::size_t i = 0; i < entries; ++i)
    index[i] = read_be64(bytes.data() + index_begin + 8 * i);
  const std::uint64_t block_size = index[entries - 2];
  const std::uint64_t last_size = index[entries - 1];
  const std::size_t blocks =
      entries - 1;  // compressed sizes of all blocks but the last, then the two sizes
  if (block_size == 0 || block_size > (std::uint64_t{1} << 34) || last_size > block_size) {
    fail(index_begin, "implausible block sizes in the index");
  }

  // What the index claims is allocated at once; a claim far beyond what blosc gives from the
  // compressed bytes at hand (LZ4, Houdini's codec, stays under 256:1) is refused before it.
  const std::uint64_t claimed = (blocks - 1) * block_size + last_size;
  if (claimed / kMaxRatio > index_begin - body_begin) {
    fail(index_begin, "the index claims " + std::to_string(claimed) + " bytes from " +
                          std::to_string(index_begin - body_begin) +
                          " compressed ones, more than blosc can give");
  }
  std::vector<std::uint8_t> out;
  out.reserve(claimed);
  std::unique_ptr<BloscScratch> scratch;
  std::size_t scratch_bytes = 0;
  std::size_t pos = body_begin;
  for (std::size_t b = 0; b < blocks; ++b) {
    if (pos + kBloscHeader > index_begin) fail(pos, "compressed block runs past the index");
    std::size_t nbytes = 0;
    std::size_t cbytes = 0;
    std::size_t bsize = 0;
    blosc_cbuffer_sizes(bytes.data() + pos, &nbytes, &cbytes, &bsize);
    if (cbytes < kBloscHeader || cbytes > index_begin - pos) {
      fail(pos, "compressed block size runs past the end of the data (truncated?)");
    }
    const std::size_t expected = (b + 1 == blocks) ? last_size : block_size;
    if (nbytes != expected) {
      fail(pos, "block " + std::to_string(b) + " holds " + std::to_string(nbytes) +
                    " bytes, the index says " + std::to_string(expected));
    }
    std::size_t validated = 0;
    // (blosc splits a buffer into internal blocks no larger than the buffer; an empty one
    // says 1.)
    if (bsize > std::max<std::size_t>(nbytes, 1) ||
        blosc_cbuffer_validate(bytes.data() + pos, cbytes, &validated) != 0 ||
        validated != nbytes) {
      fail(pos, "corrupt compressed block " + std::to_string(b));
    }
    if (b + 1 < blocks && index[b] != cbytes) {
      fail(index_begin,
           "block index disagrees with the compressed size of block " + std::to_string(b));
    }
    std::size_t typesize = 0;
    int flags = 0;
    blosc_cbuffer_metainfo(bytes.data() + pos, &typesize, &flags);
    if (const std::size_t need = blosc_scratch_bytes(bsize, typesize); need > scratch_bytes) {
      scratch.reset();
      scratch = std::make_unique<BloscScratch>(need, 1);
      scratch_bytes = need;
    }
    const std::size_t old = out.size();
    out.resize(old + nbytes);
    const int got = scratch->run(
        [&] { return blosc_decompress_ctx(bytes.data() + pos, out.data() + old, nbytes, 1); });
    if (got < 0 || static_cast<std::size_t>(got) != nbytes) {
      fail(pos, "cannot decompress block " + std::to_string(b) + " (corrupt data)");
    }
    pos += cbytes;
  }
  if (pos != index_begin) fail(pos, "unexpected bytes between the last block and the index");
  return out;
}

void compress(std::span<const std::uint8_t> payload, std::vector<std::uint8_t>& r_out,
              Codec codec) {
  const char* const codec_name = codec == Codec::Zstd ? "zstd" : "lz4";
  // Every block is compressed on its own (as Houdini reads them), so the blocks go in parallel
  // into slots of `r_out` as large as a block can grow, and are then moved down one after
  // another: the same bytes as one block after another on one thread.
  constexpr std::size_t kStart = 12;  // header and metadata length
  constexpr std::size_t kSlot = kBlockSize + BLOSC_MAX_OVERHEAD;
  const std::size_t blocks =
      std::max<std::size_t>(1, (payload.size() + kBlockSize - 1) / kBlockSize);
  const std::size_t index_size = 8 * (blocks + 2) + 4;
  // (Grown by resize only past what the buffer already holds, so that a reused buffer is not
  // zeroed again.)
  const std::size_t need = kStart + blocks * kSlot + index_size;
  if (r_out.size() < need) r_out.resize(need);
  std::uint8_t* const data = r_out.data();
  std::vector<int> sizes(blocks, 0);
  BloscScratch scratch(blosc_scratch_bytes(kBlockSize, 4),
                       std::min<std::size_t>(blocks, tbb::this_task_arena::max_concurrency()));
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, blocks, 1), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t b = r.begin(); b < r.end(); ++b) {
          const std::size_t begin = b * kBlockSize;
          const std::size_t n = std::min(kBlockSize, payload.size() - begin);
          sizes[b] = scratch.run([&] {
            return blosc_compress_ctx(9, BLOSC_SHUFFLE, 4, n, payload.data() + begin,
                                      data + kStart + b * kSlot, kSlot, codec_name, 0, 1);
          });
        }
      });
  if (std::any_of(sizes.begin(), sizes.end(), [](int c) { return c <= 0; })) {
    throw std::runtime_error("blosc compression failed");
  }
  std::memcpy(data, kHeader, 4);
  std::memset(data + 4, 0, 8);  // no metadata
  // Each block moves down to where the previous one ends (never above its slot).
  std::size_t at = kStart;
  for (std::size_t b = 0; b < blocks; ++b) {
    std::memmove(data + at, data + kStart + b * kSlot, static_cast<std::size_t>(sizes[b]));
    at += static_cast<std::size_t>(sizes[b]);
  }
  r_out.resize(at);
  // The index: the compressed sizes of every block but the last, the block size, the last
  // block's size, the index's own length.
  const std::size_t index_begin = r_out.size();
  for (std::size_t b = 0; b + 1 < blocks; ++b)
    append_be64(r_out, static_cast<std::uint64_t>(sizes[b]));
  append_be64(r_out, kBlockSize);
  append_be64(r_out, payload.size() - (blocks - 1) * kBlockSize);
  append_be64(r_out, r_out.size() - index_begin);
  for (const char c : kFooter) r_out.push_back(static_cast<std::uint8_t>(c));
}

std::vector<std::uint8_t> compress(std::span<const std::uint8_t> payload, Codec codec) {
  std::vector<std::uint8_t> out;
  compress(payload, out, codec);
  return out;
}

}  // namespace hair::io::scf
