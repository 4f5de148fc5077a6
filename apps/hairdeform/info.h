// `hairdeform info`: a description of a geometry file for TDs and scripts.
#pragma once

#include <filesystem>
#include <string>

#include "hair/io/error.h"

namespace hair::app {

/// Returns the description of `path` as text or JSON; warnings met while reading are appended
/// to `r_warnings`. Throws io::IoError.
std::string describe_file(const std::filesystem::path& path, bool as_json,
                          io::Warnings& r_warnings);

}  // namespace hair::app
