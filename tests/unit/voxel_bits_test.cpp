// VoxelBits (map/voxel_bits.h): one bit per voxel, dense or sparse; random operations against a
// std::vector<bool>, and clearing never allocates a page.
#include "faep/map/voxel_bits.h"

#include <gtest/gtest.h>

#include <random>
#include <vector>

namespace faep::map {
namespace {

TEST(VoxelBits, MatchesAReferenceDenseAndSparse) {
  for (const int page_bits : {0, 7, 10}) {
    const size_t n = 100003;  // not a multiple of 64 or of a page
    VoxelBits bits;
    bits.reset(n, page_bits);
    EXPECT_EQ(bits.size(), n);
    EXPECT_EQ(bits.sparse(), page_bits > 0);
    std::vector<bool> ref(n, false);
    std::mt19937_64 rng(static_cast<uint64_t>(page_bits) + 1);
    std::uniform_int_distribution<size_t> pick(0, n - 1);
    for (int k = 0; k < 50000; ++k) {
      const size_t i = k % 7 == 0 ? (k % 2 ? n - 1 : 0) : pick(rng);
      if (rng() % 3 == 0) {
        bits.clear(i);
        ref[i] = false;
      } else {
        bits.set(i);
        ref[i] = true;
      }
    }
    size_t differ = 0;
    for (size_t i = 0; i < n; ++i) differ += bits.get(i) != ref[i];
    EXPECT_EQ(differ, 0u) << "page_bits " << page_bits;
  }
}

TEST(VoxelBits, SparseClearDoesNotAllocate) {
  VoxelBits bits;
  bits.reset(1 << 20, 10);
  const size_t empty = bits.bytes();
  for (size_t i = 0; i < (1u << 20); i += 997) bits.clear(i);
  EXPECT_EQ(bits.bytes(), empty);
  bits.set(5000);
  EXPECT_GT(bits.bytes(), empty);
  EXPECT_TRUE(bits.get(5000));
  EXPECT_FALSE(bits.get(5001));
  // A page of 2^10 voxels is 16 words: 128 bytes of bits, against 1 KiB as bytes. Pages come in
  // chunks of 16, plus the page list's bookkeeping.
  EXPECT_LE(bits.bytes() - empty, 16u * 128u + 64u);
}

}  // namespace
}  // namespace faep::map
