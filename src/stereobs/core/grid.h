// A dense 3D grid of voxels, x fastest: index = i + nx (j + ny k).
//
//   Grid3<uint8_t> v(Extent3{64, 64, 64});
//   v(1, 2, 3) = 200;
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "stereobs/core/check.h"

namespace stereobs {

struct Extent3 {
  int64_t nx = 0, ny = 0, nz = 0;

  int64_t Count() const { return nx * ny * nz; }
  bool operator==(const Extent3&) const = default;
};

template <typename T>
class Grid3 {
 public:
  using value_type = T;

  Grid3() = default;
  explicit Grid3(Extent3 extent, T fill = T{})
      : extent_(extent), data_(static_cast<size_t>(extent.Count()), fill) {
    STEREOBS_CHECK(extent.nx >= 0 && extent.ny >= 0 && extent.nz >= 0);
  }

  const Extent3& extent() const { return extent_; }
  int64_t size() const { return static_cast<int64_t>(data_.size()); }
  int64_t Index(int64_t i, int64_t j, int64_t k) const {
    STEREOBS_DCHECK(i >= 0 && i < extent_.nx && j >= 0 && j < extent_.ny && k >= 0 &&
                    k < extent_.nz);
    return i + extent_.nx * (j + extent_.ny * k);
  }
  T& operator()(int64_t i, int64_t j, int64_t k) { return data_[Index(i, j, k)]; }
  const T& operator()(int64_t i, int64_t j, int64_t k) const { return data_[Index(i, j, k)]; }
  T& operator[](int64_t n) { return data_[static_cast<size_t>(n)]; }
  const T& operator[](int64_t n) const { return data_[static_cast<size_t>(n)]; }

  T* data() { return data_.data(); }
  const T* data() const { return data_.data(); }
  // The voxels of slice k (nx * ny of them).
  T* Slice(int64_t k) { return data_.data() + k * extent_.nx * extent_.ny; }
  const T* Slice(int64_t k) const { return data_.data() + k * extent_.nx * extent_.ny; }

  bool operator==(const Grid3&) const = default;

 private:
  Extent3 extent_;
  std::vector<T> data_;
};

}  // namespace stereobs
