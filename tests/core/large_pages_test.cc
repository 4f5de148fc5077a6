// The allocator of the per-frame point arrays (large_pages.h).
#include "hair/large_pages.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

namespace hair {
namespace {

TEST(LargePages, LargeBlocksStartOnALargePageAndSmallOnesAreOrdinary) {
  for (const std::size_t bytes : {kLargePageBytes, 5 * kLargePageBytes + 3}) {
    auto* block = static_cast<unsigned char*>(allocate_large(bytes));
    ASSERT_NE(block, nullptr);
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(block) % kLargePageBytes, 0u) << bytes << " bytes";
    std::memset(block, 0xab, bytes);
    EXPECT_EQ(block[bytes - 1], 0xab);
    free_large(block);
  }
  for (const std::size_t bytes :
       {std::size_t(0), std::size_t(1), std::size_t(4096), kLargePageBytes - 1}) {
    auto* block = static_cast<unsigned char*>(allocate_large(bytes));
    ASSERT_NE(block, nullptr) << bytes << " bytes";
    if (bytes > 0) block[bytes - 1] = 1;
    free_large(block);
  }
  free_large(nullptr);
}

TEST(LargePages, VectorKeepsItsValuesWhenItGrowsPastALargePage) {
  LargeVector<float> v;
  for (int i = 0; i < 1000; ++i) v.push_back(static_cast<float>(i));
  v.resize(3 * kLargePageBytes / sizeof(float), -1.0f);
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(v.data()) % kLargePageBytes, 0u);
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(v[i], static_cast<float>(i));
  EXPECT_EQ(v.back(), -1.0f);
}

#if defined(__linux__)
/// The VmFlags of the mapping holding `address`, from /proc/self/smaps.
std::string mapping_flags(const void* address) {
  std::ifstream smaps("/proc/self/smaps");
  const auto at = reinterpret_cast<std::uintptr_t>(address);
  std::string line;
  bool inside = false;
  while (std::getline(smaps, line)) {
    std::uintptr_t low = 0, high = 0;
    char dash = 0;
    std::istringstream range(line);
    if (range >> std::hex >> low >> dash >> high && dash == '-') {
      inside = low <= at && at < high;
    } else if (inside && line.rfind("VmFlags:", 0) == 0) {
      return line;
    }
  }
  return {};
}

TEST(LargePages, LargeBlocksAreAdvisedForHugePages) {
  void* block = allocate_large(4 * kLargePageBytes);
  const std::string flags = mapping_flags(block);
  free_large(block);
  ASSERT_FALSE(flags.empty()) << "no mapping in /proc/self/smaps holds the block";
  // "hg": madvise(MADV_HUGEPAGE) took (whether the kernel then grants huge pages is its choice).
  EXPECT_NE(flags.find(" hg"), std::string::npos) << flags;
}
#endif

}  // namespace
}  // namespace hair
