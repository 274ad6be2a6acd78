// A ray as the marching loops see it: in voxel coordinates, clipped to the volume.
#pragma once

#include <cstdint>

#include "stereobs/core/grid.h"
#include "stereobs/render/camera.h"

namespace stereobs::render {

// Sample m (0 <= m < n) is at (u, v, w) + m (du, dv, dw).
struct VoxelRay {
  float u = 0, v = 0, w = 0;     // first sample
  float du = 0, dv = 0, dw = 0;  // one step
  int64_t n = 0;
};

// The samples of `ray` through a volume of extent e at the given step; n = 0 when it misses.
VoxelRay ToVoxelRay(const Ray& ray, const Extent3& e, double step);

}  // namespace stereobs::render
