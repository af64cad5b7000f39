// VoxelBits: one bit per voxel on VoxelPages<uint64_t> words, dense or sparse like the map's buffers
// (a sparse page of 2^page_bits voxels is 2^(page_bits - 6) words, allocated on the first set bit).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>

#include "faep/map/voxel_pages.h"

namespace faep::map {

class VoxelBits {
 public:
  // n voxels, all clear. page_bits <= 0: dense; otherwise sparse pages of 2^page_bits voxels
  // (at least 128).
  void reset(size_t n, int page_bits) {
    size_ = n;
    words_.reset((n + 63) >> 6, page_bits <= 0 ? 0 : std::max(1, page_bits - 6), 0);
  }
  bool get(size_t i) const { return (words_.get(i >> 6) >> (i & 63)) & 1u; }
  void set(size_t i) { words_.at(i >> 6) |= uint64_t{1} << (i & 63); }
  // Clears the bit without allocating a page that reads as clear already.
  void clear(size_t i) {
    if (words_.allocated(i >> 6)) words_.at(i >> 6) &= ~(uint64_t{1} << (i & 63));
  }
  size_t size() const { return size_; }
  bool sparse() const { return words_.sparse(); }
  size_t bytes() const { return words_.bytes(); }

 private:
  size_t size_ = 0;
  VoxelPages<uint64_t> words_;
};

}  // namespace faep::map
