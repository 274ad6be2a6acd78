// A signal s, known exactly, added to the background under H1 (eq 5).
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <string>

#include "stereobs/core/grid.h"

namespace stereobs::object {

// Voxels [lo, hi) along each axis.
struct VoxelBox {
  std::array<int64_t, 3> lo{}, hi{};
  bool Contains(int64_t i, int64_t j, int64_t k) const {
    return i >= lo[0] && i < hi[0] && j >= lo[1] && j < hi[1] && k >= lo[2] && k < hi[2];
  }
  bool empty() const { return hi[0] <= lo[0] || hi[1] <= lo[1] || hi[2] <= lo[2]; }
};

// The voxels in both boxes (empty() when none).
inline VoxelBox Intersection(const VoxelBox& a, const VoxelBox& b) {
  VoxelBox c;
  for (int i = 0; i < 3; ++i) {
    c.lo[i] = std::max(a.lo[i], b.lo[i]);
    c.hi[i] = std::min(a.hi[i], b.hi[i]);
  }
  return c;
}

// The voxels of box `b` of `g`, as a grid of the box's extent.
template <typename T>
Grid3<T> Crop(const Grid3<T>& g, const VoxelBox& b) {
  Grid3<T> out(Extent3{b.hi[0] - b.lo[0], b.hi[1] - b.lo[1], b.hi[2] - b.lo[2]});
  for (int64_t k = b.lo[2]; k < b.hi[2]; ++k)
    for (int64_t j = b.lo[1]; j < b.hi[1]; ++j)
      std::copy(&g(b.lo[0], j, k), &g(b.lo[0], j, k) + (b.hi[0] - b.lo[0]),
                &out(0, j - b.lo[1], k - b.lo[2]));
  return out;
}

class Signal {
 public:
  virtual ~Signal() = default;
  // The voxels where the signal may be non-zero, within `extent`.
  virtual VoxelBox Support(const Extent3& extent) const = 0;
  // The signal at voxel (i, j, k); zero outside Support.
  virtual double ValueAt(int64_t i, int64_t j, int64_t k) const = 0;
  // The centre in voxel coordinates.
  virtual std::array<double, 3> Centre() const = 0;
  virtual std::string Name() const = 0;
};

}  // namespace stereobs::object
