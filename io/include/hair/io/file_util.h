/// \file
/// Whole-file reading and atomic writing. A write goes to a temporary file beside the target
/// and is renamed into place only when complete, so a failed run never leaves a half-written
/// output.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <vector>

namespace hair::io {

/// Returns the bytes of `path`; throws IoError when it is missing or unreadable.
std::vector<std::uint8_t> read_file_bytes(const std::filesystem::path& path);

/// Writes `bytes` to `path` atomically (temporary file + rename). Creates missing parent
/// folders. Throws IoError on failure, leaving no file behind.
void write_file_atomic(const std::filesystem::path& path, std::span<const std::uint8_t> bytes);
void write_file_atomic(const std::filesystem::path& path, const std::string& text);

/// Calls `write(temporary_path)` and renames the result to `path`; removes the temporary file
/// if `write` throws. For writers (such as VTK's) that need a file name of their own.
void write_via_temporary(const std::filesystem::path& path,
                         const std::function<void(const std::filesystem::path&)>& write);

/// Makes SIGTERM, SIGINT and SIGHUP first remove the temporary files of writes in progress,
/// then end the process as the signal would, so an interrupted run leaves only complete files.
/// (SIGKILL cannot be caught: it may leave `<name>.tmpXXXXXXXX` files beside the outputs, never
/// a partial file under an output's name.) For programs; a library embedder keeps its own
/// handlers.
void remove_temporaries_on_termination();

/// Returns the lower-case format suffix: ".bgeo.sc", ".geo", ".obj", ... (double suffixes for
/// ".bgeo.sc", ".geo.sc" and ".pc2.sc").
std::string format_suffix(const std::filesystem::path& path);

}  // namespace hair::io
