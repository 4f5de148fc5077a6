// Private to hair::io: byte buffers that outlive one write. A frame sequence writes files of
// about the same size every frame; a fresh buffer of tens of megabytes would be page-faulted
// and zeroed by the kernel on every write (a quarter of a .bgeo.sc frame's writing time before
// this pool), while a buffer given back keeps its pages for the next one.
#pragma once

#include <cstdint>
#include <vector>

namespace hair::io {

/// A buffer taken from the pool for one scope and given back (its capacity kept) when the
/// scope ends. The pool keeps a few buffers; one taken while the pool is empty starts empty.
/// Safe to use from several threads at once (each buffer belongs to one owner at a time).
class PooledBytes {
 public:
  PooledBytes();
  ~PooledBytes();
  PooledBytes(const PooledBytes&) = delete;
  PooledBytes& operator=(const PooledBytes&) = delete;

  /// The buffer emptied (size 0, the capacity of its earlier uses kept), for appending to.
  std::vector<std::uint8_t>& emptied() {
    bytes_.clear();
    return bytes_;
  }
  /// The buffer as it is.
  std::vector<std::uint8_t>& bytes() { return bytes_; }
  /// At least `n` bytes of scratch whose contents are unspecified (a buffer that already holds
  /// `n` bytes is not written over, as resizing an emptied one would zero it).
  std::uint8_t* at_least(std::size_t n) {
    if (bytes_.size() < n) bytes_.resize(n);
    return bytes_.data();
  }

 private:
  std::vector<std::uint8_t> bytes_;
};

}  // namespace hair::io
