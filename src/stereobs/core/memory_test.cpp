#include "stereobs/core/memory.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

namespace stereobs {
namespace {

TEST(LargeAllocator, large_blocks_are_aligned_to_huge_pages_and_reused_when_freed) {
  const size_t bytes = size_t{5} << 20;  // 5 MiB: rounded up to 6
  void* a = AllocateLarge(bytes);
  EXPECT_EQ(reinterpret_cast<uintptr_t>(a) % (size_t{2} << 20), 0u);
  static_cast<char*>(a)[bytes - 1] = 1;  // the whole block is ours
  FreeLarge(a, bytes);
  void* b = AllocateLarge(bytes - 100);  // the same rounded size: the kept block
  EXPECT_EQ(a, b);
  void* c = AllocateLarge(bytes);  // none kept now: a new one
  EXPECT_NE(c, b);
  FreeLarge(b, bytes - 100);
  FreeLarge(c, bytes);
}

TEST(LargeAllocator, small_blocks_and_vectors_work_as_usual) {
  void* p = AllocateLarge(100);
  ASSERT_NE(p, nullptr);
  FreeLarge(p, 100);
  std::vector<uint32_t, LargeAllocator<uint32_t>> v(size_t{3} << 20, 7u);  // 12 MiB
  EXPECT_EQ(v.front(), 7u);
  EXPECT_EQ(v.back(), 7u);
  v.resize(10);
  v.shrink_to_fit();
  EXPECT_EQ(v[9], 7u);
}

TEST(KeepFreedMemoryForReuse, the_c_library_takes_both_settings) {
#ifdef __GLIBC__
  EXPECT_TRUE(KeepFreedMemoryForReuse());
#else
  EXPECT_FALSE(KeepFreedMemoryForReuse());
#endif
}

TEST(PeakMemory, is_at_least_what_this_process_touched) {
  std::vector<char> block(size_t{64} << 20, 1);  // 64 MiB, every page written
  EXPECT_GE(PeakMemoryBytes(), block.size());
  EXPECT_EQ(block[block.size() / 2], 1);
}

}  // namespace
}  // namespace stereobs
