// The cache-bypassing copy the deformer writes its output with, and the line-aligned storage.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "kernel/blend.h"
#include "line_storage.h"

namespace hair {
namespace {

TEST(LineStorage, DataStartsOnACacheLine) {
  for (const std::size_t n : {1, 3, 17, 1000}) {
    const LineVector<float> v(n, 1.0f);
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(v.data()) % 64, 0u) << n << " floats";
  }
}

TEST(StreamFloats, CopiesEveryFloatAtEveryAlignmentAndTouchesNothingElse) {
  constexpr float kSentinel = -7.5f;
  std::vector<float> source(200);
  for (std::size_t i = 0; i < source.size(); ++i) source[i] = 0.25f * static_cast<float>(i) + 1.0f;
  LineVector<float> target(256);
  // Every start within a line (16 floats), with counts that end inside a line, on a boundary,
  // and span several whole lines.
  for (int start = 0; start < 16; ++start) {
    for (const int count : {0, 1, 3, 15, 16, 17, 31, 32, 33, 48, 64, 95, 130}) {
      std::fill(target.begin(), target.end(), kSentinel);
      blend::stream_floats(source.data(), target.data() + start, static_cast<std::size_t>(count));
      blend::fence_streamed();
      for (int i = 0; i < static_cast<int>(target.size()); ++i) {
        const bool inside = i >= start && i < start + count;
        ASSERT_EQ(target[i], inside ? source[i - start] : kSentinel)
            << "float " << i << ", copy of " << count << " floats to offset " << start;
      }
    }
  }
}

}  // namespace
}  // namespace hair
