// OpenEXR writer for preview images: channels as given, standard camera attributes, ZIP.
#include "hair/io/exr.h"

#include <Imath/half.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFloatAttribute.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIntAttribute.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfStandardAttributes.h>
#include <OpenEXR/ImfStringAttribute.h>

#include <cmath>

#include "hair/io/error.h"
#include "hair/io/file_util.h"

namespace hair::io {

namespace {

Imath::M44f to_imath(const Eigen::Matrix4f& m) {
  Imath::M44f out;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) out[r][c] = m(r, c);
  }
  return out;
}

}  // namespace

void write_exr(const std::filesystem::path& path, const ExrImage& image) {
  const std::size_t pixels = static_cast<std::size_t>(image.width) * image.height;
  for (const ExrChannel& c : image.channels) {
    if (c.values.size() != pixels)
      throw IoError(path, "channel " + c.name + " has the wrong number of pixels");
  }
  Imf::Header header(image.width, image.height);
  header.compression() = Imf::ZIP_COMPRESSION;
  Imf::addWorldToCamera(header, to_imath(image.world_to_camera));
  Imf::addWorldToNDC(header, to_imath(image.world_to_ndc));
  const int fps_num = static_cast<int>(std::lround(image.frames_per_second * 1000.0));
  Imf::addFramesPerSecond(header, Imf::Rational(fps_num, 1000));
  for (const auto& [key, value] : image.strings) header.insert(key, Imf::StringAttribute(value));
  for (const auto& [key, value] : image.floats) header.insert(key, Imf::FloatAttribute(value));
  for (const auto& [key, value] : image.ints) header.insert(key, Imf::IntAttribute(value));
  // Halves are converted into buffers of their own; floats are written from the input.
  std::vector<std::vector<half>> halves;
  Imf::FrameBuffer frame_buffer;
  for (const ExrChannel& c : image.channels) {
    if (c.half) {
      header.channels().insert(c.name, Imf::Channel(Imf::HALF));
      halves.emplace_back(c.values.begin(), c.values.end());
      frame_buffer.insert(
          c.name, Imf::Slice(Imf::HALF, reinterpret_cast<char*>(halves.back().data()), sizeof(half),
                             sizeof(half) * image.width));
    } else {
      header.channels().insert(c.name, Imf::Channel(Imf::FLOAT));
      frame_buffer.insert(
          c.name,
          Imf::Slice(Imf::FLOAT, const_cast<char*>(reinterpret_cast<const char*>(c.values.data())),
                     sizeof(float), sizeof(float) * image.width));
    }
  }
  write_via_temporary(path, [&](const std::filesystem::path& tmp) {
    try {
      Imf::OutputFile file(tmp.c_str(), header);
      file.setFrameBuffer(frame_buffer);
      file.writePixels(image.height);
    } catch (const std::exception& e) {
      throw IoError(path, std::string("cannot write the EXR: ") + e.what());
    }
  });
}

}  // namespace hair::io
