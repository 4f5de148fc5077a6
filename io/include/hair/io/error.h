/// \file
/// Errors and warnings for bad external input. Every message names the file and, where there is
/// one, the element (curve, point, attribute, byte offset) and the offending value.
#pragma once

#include <filesystem>
#include <new>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "hair/text.h"

namespace hair::io {

/// A file could not be read or written, or its content is invalid. `what()` is one line:
/// "<path>: <message>", the message made printable and at most 300 characters (`one_line`)
/// whatever bytes of the file it quotes.
class IoError : public std::runtime_error {
 public:
  IoError(const std::filesystem::path& path, const std::string& message)
      : IoError(path, Clean{one_line(message)}) {}

  const std::filesystem::path& path() const { return path_; }
  /// The message without the path.
  const std::string& message() const { return message_; }

 private:
  struct Clean {
    std::string text;
  };
  IoError(const std::filesystem::path& path, Clean clean)
      : std::runtime_error(path.string() + ": " + clean.text),
        path_(path),
        message_(std::move(clean.text)) {}

  std::filesystem::path path_;
  std::string message_;
};

/// The message of a JSON parse error in the project's words: where (line, column), what was
/// wrong and what was expected, without the library's exception ids or the bytes it last read.
/// `library_message` is the `what()` of an nlohmann::json exception.
std::string describe_json_error(std::string_view library_message);

/// Runs `fn`; an allocation that fails in it becomes an IoError naming `path` and what was being
/// done (`doing`, e.g. "while reading it"), so that out of memory is one line like any other.
template <class Fn>
auto naming_out_of_memory(const std::filesystem::path& path, const std::string& doing, Fn&& fn)
    -> decltype(fn()) {
  try {
    return fn();
  } catch (const std::bad_alloc&) {
    throw IoError(path, out_of_memory(doing));
  }
}

/// Warnings collected while reading or writing (constructs that were skipped or converted).
/// Each warning is one line that already names the file.
using Warnings = std::vector<std::string>;

}  // namespace hair::io
