// Reading a volume between voxel centres, as a GPU reads a 3D texture: trilinear or nearest,
// clamp-to-edge. Coordinates are voxel coordinates (voxel (i, j, k) at (i, j, k)).
//
//   VolumeSampler sampler(grid);
//   float v = sampler.Trilinear(10.25f, 3.5f, 0.0f);
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "stereobs/core/grid.h"

namespace stereobs::render {

template <typename T>
struct VolumeSampler {
  const T* data;
  int nx, ny, nz;
  int64_t sy, sz;

  explicit VolumeSampler(const Grid3<T>& g)
      : data(g.data()),
        nx(static_cast<int>(g.extent().nx)),
        ny(static_cast<int>(g.extent().ny)),
        nz(static_cast<int>(g.extent().nz)),
        sy(g.extent().nx),
        sz(g.extent().nx * g.extent().ny) {}

  float At(int i, int j, int k) const {
    return static_cast<float>(data[i + sy * j + sz * k]);
  }

  float Nearest(float u, float v, float w) const {
    const int i = std::clamp(static_cast<int>(std::floor(u + 0.5f)), 0, nx - 1);
    const int j = std::clamp(static_cast<int>(std::floor(v + 0.5f)), 0, ny - 1);
    const int k = std::clamp(static_cast<int>(std::floor(w + 0.5f)), 0, nz - 1);
    return At(i, j, k);
  }

  float Trilinear(float u, float v, float w) const {
    const float fu = std::floor(u), fv = std::floor(v), fw = std::floor(w);
    const float ax = u - fu, ay = v - fv, az = w - fw;
    const int i = static_cast<int>(fu), j = static_cast<int>(fv), k = static_cast<int>(fw);
    const int i0 = std::max(i, 0), i1 = std::min(i + 1, nx - 1);
    const int j0 = std::max(j, 0), j1 = std::min(j + 1, ny - 1);
    const int k0 = std::max(k, 0), k1 = std::min(k + 1, nz - 1);
    auto lerp = [](float a, float b, float t) { return a + t * (b - a); };
    const float c00 = lerp(At(i0, j0, k0), At(i1, j0, k0), ax);
    const float c10 = lerp(At(i0, j1, k0), At(i1, j1, k0), ax);
    const float c01 = lerp(At(i0, j0, k1), At(i1, j0, k1), ax);
    const float c11 = lerp(At(i0, j1, k1), At(i1, j1, k1), ax);
    return lerp(lerp(c00, c10, ay), lerp(c01, c11, ay), az);
  }
};

}  // namespace stereobs::render
