// Private to hair::io: the SideFX "scf1" container of .bgeo.sc files (blosc-compressed blocks
// of 1 MiB with a block index and footer).
#pragma once

#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "blosc1.h"

namespace hair::io::scf {

/// Whether `bytes` start with the scf1 header.
bool is_scf(std::span<const std::uint8_t> bytes);

/// A bad or truncated container; the message starts with the byte offset.
struct CorruptError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Returns the decompressed payload; throws CorruptError on a bad or truncated container (and
/// std::bad_alloc, or TBB's error when it cannot start a thread, as they come).
std::vector<std::uint8_t> decompress(std::span<const std::uint8_t> bytes);

/// The blosc codec of the blocks. Houdini writes LZ4; zstd packs float data about 8 % smaller
/// and is used for the repository's large data files. `decompress` reads either (and the
/// other blosc codecs).
using Codec = blosc1::Codec;

/// Compresses `payload` the way Houdini writes .sc files: 1 MiB blocks, blosc (LZ4 unless
/// asked otherwise), byte shuffle with type size 4, followed by the block index and footer.
/// The blocks are compressed in parallel (TBB); the bytes do not depend on the thread count.
std::vector<std::uint8_t> compress(std::span<const std::uint8_t> payload, Codec codec = Codec::Lz4);
/// The same into `r_out` (its contents replaced; its capacity is reused).
void compress(std::span<const std::uint8_t> payload, std::vector<std::uint8_t>& r_out,
              Codec codec = Codec::Lz4);

}  // namespace hair::io::scf
