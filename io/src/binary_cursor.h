// Private to hair::io: bounds-checked little-endian reads from a byte buffer.
#pragma once

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <span>
#include <string>

#include "hair/io/error.h"

namespace hair::io {

class BinaryCursor {
 public:
  BinaryCursor(std::span<const std::uint8_t> bytes, const std::filesystem::path& path)
      : bytes_(bytes), path_(path) {}

  /// Reads a T at absolute byte `offset`; `what` names the field in the error.
  template <class T>
  T at(std::size_t offset, const char* what) const {
    if (offset > bytes_.size() || sizeof(T) > bytes_.size() - offset) {
      throw IoError(path_, std::string("truncated: ") + what + " at byte " +
                               std::to_string(offset) + " is past the end of the file (" +
                               std::to_string(bytes_.size()) + " bytes)");
    }
    T v;
    std::memcpy(&v, bytes_.data() + offset, sizeof(T));
    return v;
  }

  /// Throws unless [offset, offset + length) lies inside the file.
  void require(std::size_t offset, std::uint64_t length, const std::string& what) const {
    if (offset > bytes_.size() || length > bytes_.size() - offset) {
      throw IoError(path_, "truncated: " + what + " needs bytes " + std::to_string(offset) + ".." +
                               std::to_string(offset + length) + " but the file has " +
                               std::to_string(bytes_.size()));
    }
  }

  std::size_t size() const { return bytes_.size(); }
  const std::uint8_t* data() const { return bytes_.data(); }

 private:
  std::span<const std::uint8_t> bytes_;
  const std::filesystem::path& path_;
};

}  // namespace hair::io
