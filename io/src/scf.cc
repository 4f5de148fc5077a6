#include "scf.h"

#include <blosc.h>

#include <cstring>
#include <stdexcept>

namespace hair::io::scf {
namespace {

constexpr char kHeader[4] = {'s', 'c', 'f', '1'};
constexpr char kFooter[4] = {'1', 'f', 'c', 's'};
constexpr std::size_t kBlockSize = 1 << 20;
constexpr std::size_t kBloscHeader = 16;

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
  for (std::size_t i = 0; i < entries; ++i) index[i] = read_be64(bytes.data() + index_begin + 8 * i);
  const std::uint64_t block_size = index[entries - 2];
  const std::uint64_t last_size = index[entries - 1];
  const std::size_t blocks = entries - 1;  // compressed sizes of all blocks but the last, then the two sizes
  if (block_size == 0 || block_size > (std::uint64_t{1} << 34) || last_size > block_size) {
    fail(index_begin, "implausible block sizes in the index");
  }

  std::vector<std::uint8_t> out;
  out.reserve((blocks - 1) * block_size + last_size);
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
    if (blosc_cbuffer_validate(bytes.data() + pos, cbytes, &validated) != 0 ||
        validated != nbytes) {
      fail(pos, "corrupt compressed block " + std::to_string(b));
    }
    if (b + 1 < blocks && index[b] != cbytes) {
      fail(index_begin, "block index disagrees with the compressed size of block " +
                            std::to_string(b));
    }
    const std::size_t old = out.size();
    out.resize(old + nbytes);
    const int got = blosc_decompress_ctx(bytes.data() + pos, out.data() + old, nbytes, 1);
    if (got < 0 || static_cast<std::size_t>(got) != nbytes) {
      fail(pos, "cannot decompress block " + std::to_string(b) + " (corrupt data)");
    }
    pos += cbytes;
  }
  if (pos != index_begin) fail(pos, "unexpected bytes between the last block and the index");
  return out;
}

std::vector<std::uint8_t> compress(std::span<const std::uint8_t> payload) {
  std::vector<std::uint8_t> out(kHeader, kHeader + 4);
  append_be64(out, 0);  // no metadata
  std::vector<std::uint64_t> compressed_sizes;  // of every block but the last
  std::size_t last_size = 0;
  std::vector<std::uint8_t> buffer(kBlockSize + BLOSC_MAX_OVERHEAD);
  std::size_t begin = 0;
  do {
    const std::size_t n = std::min(kBlockSize, payload.size() - begin);
    const int c = blosc_compress_ctx(9, BLOSC_SHUFFLE, 4, n, payload.data() + begin, buffer.data(),
                                     buffer.size(), "lz4", 0, 1);
    if (c <= 0) throw std::runtime_error("blosc compression failed");
    out.insert(out.end(), buffer.begin(), buffer.begin() + c);
    last_size = n;
    begin += n;
    if (begin < payload.size()) compressed_sizes.push_back(static_cast<std::uint64_t>(c));
  } while (begin < payload.size());
  const std::size_t index_begin = out.size();
  for (const std::uint64_t c : compressed_sizes) append_be64(out, c);
  append_be64(out, kBlockSize);
  append_be64(out, last_size);
  append_be64(out, out.size() - index_begin);
  out.insert(out.end(), kFooter, kFooter + 4);
  return out;
}

}  // namespace hair::io::scf
