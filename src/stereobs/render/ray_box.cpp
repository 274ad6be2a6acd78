#include "stereobs/render/ray_box.h"

#include <algorithm>
#include <limits>

namespace stereobs::render {

Box VolumeBox(double nx, double ny, double nz) {
  return {{-nx / 2, -ny / 2, -nz / 2}, {nx / 2, ny / 2, nz / 2}};
}

Interval IntersectBox(const Ray& ray, const Box& box) {
  double enter = 0.0, exit = std::numeric_limits<double>::infinity();
  for (int axis = 0; axis < 3; ++axis) {
    const double o = ray.origin[axis], d = ray.direction[axis];
    const double lo = box.lo[axis], hi = box.hi[axis];
    if (d == 0.0) {
      if (o < lo || o > hi) return {};  // parallel to the slab and outside it
      continue;                         // parallel and inside: no constraint
    }
    const double inv = 1.0 / d;
    double t0 = (lo - o) * inv, t1 = (hi - o) * inv;
    if (t0 > t1) std::swap(t0, t1);
    enter = std::max(enter, t0);
    exit = std::min(exit, t1);
    if (enter > exit) return {};
  }
  return {enter, exit, true};
}

}  // namespace stereobs::render
