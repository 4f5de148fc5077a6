// Content hashes for the capture cache: SHA-256 (OpenSSL) over text and whole files.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace hair::app {

/// Accumulates SHA-256 over pieces of text and files; each piece is prefixed by its length so
/// that no two different sequences of pieces hash alike.
class ContentHash {
 public:
  ContentHash();
  ~ContentHash();
  ContentHash(const ContentHash&) = delete;
  ContentHash& operator=(const ContentHash&) = delete;

  void add_text(std::string_view text);
  /// Adds the bytes of the file at `path`; throws io::IoError naming it when it cannot be read.
  void add_file(const std::filesystem::path& path);
  /// The digest as 64 lowercase hex digits (the hash cannot be extended afterwards).
  std::string hex();

 private:
  void update(const void* data, std::size_t size);
  struct Context;
  Context* context_;
};

}  // namespace hair::app
