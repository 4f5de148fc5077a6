/// \file
/// Errors and warnings for bad external input. Every message names the file and, where there is
/// one, the element (curve, point, attribute, byte offset) and the offending value.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace hair::io {

/// A file could not be read or written, or its content is invalid. `what()` is one line:
/// "<path>: <message>".
class IoError : public std::runtime_error {
 public:
  IoError(const std::filesystem::path& path, const std::string& message)
      : std::runtime_error(path.string() + ": " + message), path_(path), message_(message) {}

  const std::filesystem::path& path() const { return path_; }
  /// The message without the path.
  const std::string& message() const { return message_; }

 private:
  std::filesystem::path path_;
  std::string message_;
};

/// Warnings collected while reading or writing (constructs that were skipped or converted).
/// Each warning is one line that already names the file.
using Warnings = std::vector<std::string>;

}  // namespace hair::io
