// A dense 3D grid of voxels, x fastest: index = i + nx (j + ny k), and the one rule that maps
// voxel coordinates to world coordinates.
//
//   Grid3<uint8_t> v(Extent3{64, 64, 64});
//   v(1, 2, 3) = 200;
//
// A grid may hold a region of a larger volume: it then knows where it sits (origin(), the whole
// volume's voxel index of its voxel (0, 0, 0)) and the whole volume's extent, so that no caller
// carries offsets beside it.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "stereobs/core/check.h"
#include "stereobs/core/vec.h"

namespace stereobs {

// The largest magnitude a voxel (a gray level, or a volume file's value) may have: far beyond
// any image, and small enough that a render's sums of thousands of voxels and a display's
// gamma stay finite in single precision.
inline constexpr double kMaxGrayLevel = 1e15;

struct Extent3 {
  int64_t nx = 0, ny = 0, nz = 0;

  int64_t Count() const { return nx * ny * nz; }
  bool operator==(const Extent3&) const = default;
};

// World coordinates put the volume's centre at the origin, x right, y up, z away from the
// viewer, one unit per voxel; the centre of voxel (i, j, k) is at (i + 1/2 - nx/2, ...), so the
// volume fills [-nx/2, nx/2] x [-ny/2, ny/2] x [-nz/2, nz/2] and its front face is z = -nz/2.
inline double VoxelToWorld(double voxel, int64_t n) {
  return voxel + 0.5 - static_cast<double>(n) / 2;
}
inline double WorldToVoxel(double world, int64_t n) {
  return world + static_cast<double>(n) / 2 - 0.5;
}
inline Vec3 VoxelToWorld(const std::array<double, 3>& v, const Extent3& e) {
  return {VoxelToWorld(v[0], e.nx), VoxelToWorld(v[1], e.ny), VoxelToWorld(v[2], e.nz)};
}
inline std::array<double, 3> WorldToVoxel(const Vec3& p, const Extent3& e) {
  return {WorldToVoxel(p.x, e.nx), WorldToVoxel(p.y, e.ny), WorldToVoxel(p.z, e.nz)};
}

template <typename T>
class Grid3 {
 public:
  using value_type = T;

  Grid3() = default;
  explicit Grid3(Extent3 extent, T fill = T{})
      : extent_(extent), whole_(extent), data_(static_cast<size_t>(extent.Count()), fill) {
    STEREOBS_CHECK(extent.nx >= 0 && extent.ny >= 0 && extent.nz >= 0);
  }

  // Marks this grid as the region of a `whole` volume whose voxel `origin` is this grid's voxel
  // (0, 0, 0).
  void PlaceIn(std::array<int64_t, 3> origin, Extent3 whole) {
    STEREOBS_CHECK(origin[0] >= 0 && origin[1] >= 0 && origin[2] >= 0);
    STEREOBS_CHECK(origin[0] + extent_.nx <= whole.nx && origin[1] + extent_.ny <= whole.ny &&
                   origin[2] + extent_.nz <= whole.nz);
    origin_ = origin;
    whole_ = whole;
  }

  const Extent3& extent() const { return extent_; }
  // The whole volume's voxel index of voxel (0, 0, 0), and the whole volume's extent: {0, 0, 0}
  // and extent() unless PlaceIn said otherwise.
  const std::array<int64_t, 3>& origin() const { return origin_; }
  const Extent3& whole_extent() const { return whole_; }
  bool IsRegion() const { return !(whole_ == extent_); }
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
  std::array<int64_t, 3> origin_{};
  Extent3 whole_;
  std::vector<T> data_;
};

}  // namespace stereobs
