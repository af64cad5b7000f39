// VoxelPages<T>: one per-voxel buffer of the occupancy map, dense (one page holding every voxel) or
// sparse (pages of 2^bits consecutive linear indices, allocated on the first write of a value other
// than the fill; until then a page reads as the fill). Reads are the same in both: two loads.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

namespace faep::map {

template <typename T>
class VoxelPages {
 public:
  // n voxels reading `fill`. page_bits <= 0: dense (all n allocated now); otherwise sparse pages
  // of 2^page_bits voxels.
  void reset(size_t n, int page_bits, T fill) {
    size_ = n;
    fill_ = fill;
    chunks_.clear();
    chunk_used_ = kChunkPages;
    allocated_pages_ = 0;
    in_use_.clear();
    free_.clear();
    if (page_bits <= 0) {
      bits_ = 63;
      mask_ = ~size_t{0} >> 1;
      dense_.assign(n, fill);
      fill_page_.clear();
      pages_.assign(1, dense_.data());
      fill_ptr_ = nullptr;  // never equal to a page: nothing is allocated later
      return;
    }
    bits_ = page_bits;
    mask_ = (size_t{1} << bits_) - 1;
    dense_.clear();
    dense_.shrink_to_fit();
    fill_page_.assign(size_t{1} << bits_, fill);
    fill_ptr_ = fill_page_.data();
    pages_.assign((n + mask_) >> bits_, fill_ptr_);
  }

  T get(size_t i) const { return pages_[i >> bits_][i & mask_]; }
  // A writable element (allocates its page when it reads as the fill).
  T& at(size_t i) {
    T*& p = pages_[i >> bits_];
    if (p == fill_ptr_) p = allocatePage(i >> bits_);
    return p[i & mask_];
  }
  // Sparse: every page goes back to a free list and reads as the fill again, so the buffer holds
  // only the pages written since the last call (per-frame marks: the caller has reset them all).
  void recycle() {
    if (!sparse()) return;
    for (size_t page : in_use_) {
      free_.push_back(pages_[page]);
      pages_[page] = fill_ptr_;
    }
    in_use_.clear();
    allocated_pages_ = 0;
  }
  void set(size_t i, T v) { at(i) = v; }
  // Writes v unless the page is not allocated and v is the fill (it reads as v already).
  void store(size_t i, T v) {
    T*& p = pages_[i >> bits_];
    if (p == fill_ptr_) {
      if (v == fill_) return;
      p = allocatePage(i >> bits_);
    }
    p[i & mask_] = v;
  }
  bool sparse() const { return fill_ptr_ != nullptr; }
  // Voxels (the n of the last reset).
  size_t size() const { return size_; }
  // Whether the page holding voxel i is allocated (always in the dense layout).
  bool allocated(size_t i) const { return pages_[i >> bits_] != fill_ptr_; }
  size_t pageSize() const { return mask_ + 1; }
  // Bytes held: voxel storage (allocated pages, or the dense buffer), and when sparse the fill page
  // and the page table.
  size_t bytes() const {
    return (dense_.size() + fill_page_.size() + chunks_.size() * kChunkPages * (mask_ + 1)) * sizeof(T) +
           (sparse() ? pages_.size() * sizeof(T*) + in_use_.capacity() * sizeof(size_t) : 0);
  }
  size_t allocatedPages() const { return allocated_pages_; }

 private:
  static constexpr size_t kChunkPages = 16;  // pages per allocation from the system

  T* allocatePage(size_t index) {
    const size_t page = mask_ + 1;
    T* p = nullptr;
    if (!free_.empty()) {
      p = free_.back();
      free_.pop_back();
    } else {
      if (chunk_used_ == kChunkPages) {
        chunks_.emplace_back(new T[kChunkPages * page]);
        chunk_used_ = 0;
      }
      p = chunks_.back().get() + chunk_used_++ * page;
    }
    for (size_t k = 0; k < page; ++k) p[k] = fill_;
    ++allocated_pages_;
    in_use_.push_back(index);
    return p;
  }

  size_t size_ = 0;
  int bits_ = 63;
  size_t mask_ = ~size_t{0} >> 1;
  T fill_{};
  std::vector<T*> pages_;
  std::vector<T> dense_;
  std::vector<T> fill_page_;
  T* fill_ptr_ = nullptr;
  std::vector<std::unique_ptr<T[]>> chunks_;
  size_t chunk_used_ = kChunkPages;
  size_t allocated_pages_ = 0;
  std::vector<size_t> in_use_;  // indices of the allocated pages (sparse)
  std::vector<T*> free_;        // recycled pages
};

}  // namespace faep::map
