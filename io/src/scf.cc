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

#include "blosc1.h"

namespace hair::io::scf {
namespace {

constexpr char kHeader[4] = {'s', 'c', 'f', '1'};
constexpr char kFooter[4] = {'1', 'f', 'c', 's'};
constexpr std::size_t kBlockSize = 1 << 20;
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
  throw CorruptError("byte " + std::to_string(offset) + ": " + what);
}

/// Memory held for libblosc1's scratch, for the blocks it decodes (codecs and filters other
/// than those of blosc1.h, which Houdini does not write). libblosc1 allocates its scratch itself
/// (a block and a shuffled block, about twice the block size) and does not check that the
/// allocation succeeded: out of memory it crashes. So the same amount is held here, allocated
/// before the call: a failure is a std::bad_alloc the caller reports. The call hands its share
/// back to the allocator just before blosc asks for the same size (glibc gives the same chunk
/// back, or maps the same size again) and takes it again afterwards. (Another thread's
/// allocation can still take it in that instant: docs/DECISIONS.md, "Out of memory".)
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

/// Scratch for the blosc frames coded by one call, one for each task running at a time: taken
/// for a frame and given back after it.
class ScratchPool {
 public:
  template <class Fn>
  auto with(Fn&& fn) {
    std::unique_ptr<blosc1::Scratch> scratch = take();
    auto result = fn(*scratch);
    give_back(std::move(scratch));
    return result;
  }

 private:
  std::unique_ptr<blosc1::Scratch> take() {
    {
      const std::lock_guard lock(mutex_);
      if (!free_.empty()) {
        std::unique_ptr<blosc1::Scratch> scratch = std::move(free_.back());
        free_.pop_back();
        return scratch;
      }
    }
    return std::make_unique<blosc1::Scratch>();
  }
  void give_back(std::unique_ptr<blosc1::Scratch> scratch) {
    const std::lock_guard lock(mutex_);
    free_.push_back(std::move(scratch));
  }

  std::mutex mutex_;
  std::vector<std::unique_ptr<blosc1::Scratch>> free_;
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
  // The blocks are checked one after another, then decoded in parallel into their places.
  struct Block {
    std::size_t pos;
    std::size_t cbytes;
    std::size_t out_at;
    std::size_t nbytes;
    bool decoded_here;
  };
  std::vector<Block> plan;
  plan.reserve(blocks);
  std::size_t pos = body_begin;
  std::size_t out_at = 0;
  for (std::size_t b = 0; b < blocks; ++b) {
    if (pos + blosc1::kHeaderBytes > index_begin) fail(pos, "compressed block runs past the index");
    const blosc1::Header header = blosc1::read_header(bytes.subspan(pos, blosc1::kHeaderBytes));
    const std::size_t nbytes = header.bytes_num;
    const std::size_t cbytes = header.frame_bytes;
    if (cbytes < blosc1::kHeaderBytes || cbytes > index_begin - pos) {
      fail(pos, "compressed block size runs past the end of the data (truncated?)");
    }
    const std::size_t expected = (b + 1 == blocks) ? last_size : block_size;
    if (nbytes != expected) {
      fail(pos, "block " + std::to_string(b) + " holds " + std::to_string(nbytes) +
                    " bytes, the index says " + std::to_string(expected));
    }
    // (blosc splits a buffer into internal blocks no larger than the buffer; an empty one
    // says 1.)
    if (header.block_bytes > std::max<std::size_t>(nbytes, 1)) {
      fail(pos, "corrupt compressed block " + std::to_string(b));
    }
    if (b + 1 < blocks && index[b] != cbytes) {
      fail(index_begin,
           "block index disagrees with the compressed size of block " + std::to_string(b));
    }
    plan.push_back({pos, cbytes, out_at, nbytes, blosc1::is_decoded_here(header)});
    pos += cbytes;
    out_at += nbytes;
  }
  if (pos != index_begin) fail(pos, "unexpected bytes between the last block and the index");

  std::vector<std::uint8_t> out(out_at);
  std::vector<const char*> errors(blocks, nullptr);
  ScratchPool pool;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, blocks, 1),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t b = r.begin(); b < r.end(); ++b) {
                        const Block& k = plan[b];
                        if (!k.decoded_here) continue;
                        errors[b] = pool.with([&](blosc1::Scratch& scratch) {
                          return blosc1::decompress(bytes.subspan(k.pos, k.cbytes), scratch,
                                                    std::span(out).subspan(k.out_at, k.nbytes));
                        });
                      }
                    });
  // Blocks of the codecs and filters decoded by libblosc1 (none that Houdini writes), one
  // after another.
  std::unique_ptr<BloscScratch> scratch;
  std::size_t scratch_bytes = 0;
  for (std::size_t b = 0; b < blocks; ++b) {
    const Block& k = plan[b];
    if (errors[b] != nullptr) {
      fail(k.pos, "corrupt compressed block " + std::to_string(b) + " (" + errors[b] + ")");
    }
    if (k.decoded_here) continue;
    std::size_t validated = 0;
    std::size_t typesize = 0;
    std::size_t bsize = 0;
    std::size_t unused = 0;
    int flags = 0;
    blosc_cbuffer_sizes(bytes.data() + k.pos, &unused, &unused, &bsize);
    blosc_cbuffer_metainfo(bytes.data() + k.pos, &typesize, &flags);
    if (blosc_cbuffer_validate(bytes.data() + k.pos, k.cbytes, &validated) != 0 ||
        validated != k.nbytes) {
      fail(k.pos, "corrupt compressed block " + std::to_string(b));
    }
    if (const std::size_t need = blosc_scratch_bytes(bsize, typesize); need > scratch_bytes) {
      scratch.reset();
      scratch = std::make_unique<BloscScratch>(need, 1);
      scratch_bytes = need;
    }
    const int got = scratch->run([&] {
      return blosc_decompress_ctx(bytes.data() + k.pos, out.data() + k.out_at, k.nbytes, 1);
    });
    if (got < 0 || static_cast<std::size_t>(got) != k.nbytes) {
      fail(k.pos, "cannot decompress block " + std::to_string(b) + " (corrupt data)");
    }
  }
  return out;
}

void compress(std::span<const std::uint8_t> payload, std::vector<std::uint8_t>& r_out,
              Codec codec) {
  // Every block is compressed on its own (as Houdini reads them), so the blocks go in parallel
  // into slots of `r_out` as large as a block can grow, and are then moved down one after
  // another: the same bytes as one block after another on one thread.
  constexpr std::size_t kStart = 12;  // header and metadata length
  constexpr std::size_t kSlot = blosc1::max_frame_bytes(kBlockSize);
  const std::size_t blocks =
      std::max<std::size_t>(1, (payload.size() + kBlockSize - 1) / kBlockSize);
  const std::size_t index_size = 8 * (blocks + 2) + 4;
  // (Grown by resize only past what the buffer already holds, so that a reused buffer is not
  // zeroed again.)
  const std::size_t need = kStart + blocks * kSlot + index_size;
  if (r_out.size() < need) r_out.resize(need);
  std::uint8_t* const data = r_out.data();
  std::vector<std::size_t> sizes(blocks, 0);
  ScratchPool pool;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, blocks, 1),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t b = r.begin(); b < r.end(); ++b) {
                        const std::size_t begin = b * kBlockSize;
                        const std::size_t n = std::min(kBlockSize, payload.size() - begin);
                        sizes[b] = pool.with([&](blosc1::Scratch& scratch) {
                          return blosc1::compress(payload.subspan(begin, n), 4, codec, scratch,
                                                  data + kStart + b * kSlot);
                        });
                      }
                    });
  std::memcpy(data, kHeader, 4);
  std::memset(data + 4, 0, 8);  // no metadata
  // Each block moves down to where the previous one ends (never above its slot).
  std::size_t at = kStart;
  for (std::size_t b = 0; b < blocks; ++b) {
    std::memmove(data + at, data + kStart + b * kSlot, sizes[b]);
    at += sizes[b];
  }
  r_out.resize(at);
  // The index: the compressed sizes of every block but the last, the block size, the last
  // block's size, the index's own length.
  const std::size_t index_begin = r_out.size();
  for (std::size_t b = 0; b + 1 < blocks; ++b) append_be64(r_out, sizes[b]);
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
