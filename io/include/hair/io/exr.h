/// \file
/// Multi-channel OpenEXR images (scanline, ZIP compression), written atomically.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

namespace hair::io {

struct ExrChannel {
  /// Channel name as compositing tools expect it ("R", "Z", "forward.u", ...).
  std::string name;
  /// width * height values, top row first.
  std::vector<float> values;
  /// Stored as 16-bit half (colour) instead of 32-bit float (depth, vectors).
  bool half = false;
};

struct ExrImage {
  int width = 0;
  int height = 0;
  std::vector<ExrChannel> channels;
  /// Standard header attributes (row-vector convention of OpenEXR: p' = p * M).
  Eigen::Matrix4f world_to_camera = Eigen::Matrix4f::Identity();
  Eigen::Matrix4f world_to_ndc = Eigen::Matrix4f::Identity();
  double frames_per_second = 24.0;
  /// Further header attributes.
  std::vector<std::pair<std::string, std::string>> strings;
  std::vector<std::pair<std::string, float>> floats;
  std::vector<std::pair<std::string, int>> ints;
};

/// Writes `image`; throws IoError naming the file.
void write_exr(const std::filesystem::path& path, const ExrImage& image);

}  // namespace hair::io
