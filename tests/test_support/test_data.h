// Test helpers: locating the third-party data of data/, temporary folders, geometry comparison.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "hair/io/geometry.h"

namespace hair::test {

/// Returns HAIR_DATA_DIR/relative (data/ of the checkout unless -DHAIR_DATA_DIR says otherwise).
/// A missing file fails the calling test loudly: the data is part of the test contract.
inline std::filesystem::path data_path(const std::string& relative) {
  const std::filesystem::path path = std::filesystem::path(HAIR_DATA_DIR) / relative;
  if (!std::filesystem::exists(path)) {
    ADD_FAILURE() << "TEST DATA MISSING: " << path << " (see data/README.md; set -DHAIR_DATA_DIR)";
  }
  return path;
}

/// A fresh empty folder under the system temp folder, removed when the object dies.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

/// Expects identical topology, attributes (bit-exact values, qualifiers) and groups.
void expect_same_geometry(const io::Geometry& a, const io::Geometry& b, const std::string& what);

}  // namespace hair::test
