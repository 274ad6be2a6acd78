#include "stereobs/render/voxel_ray.h"

#include "stereobs/render/ray_box.h"
#include "stereobs/render/ray_caster.h"

namespace stereobs::render {

// The ray in voxel coordinates, clipped to the box; n = 0 when it misses.
VoxelRay ToVoxelRay(const Ray& ray, const Extent3& e, double step) {
  const auto nx = static_cast<double>(e.nx), ny = static_cast<double>(e.ny),
             nz = static_cast<double>(e.nz);
  const Interval hit = IntersectBox(ray, VolumeBox(nx, ny, nz));
  VoxelRay r{};
  if (!hit.hit) return r;
  r.n = SampleCount(hit.exit - hit.enter, step);
  const double t = hit.enter + 0.5 * step;
  const std::array<double, 3> first = WorldToVoxel(ray.origin + ray.direction * t, e);
  r.u = static_cast<float>(first[0]);
  r.v = static_cast<float>(first[1]);
  r.w = static_cast<float>(first[2]);
  r.du = static_cast<float>(ray.direction.x * step);
  r.dv = static_cast<float>(ray.direction.y * step);
  r.dw = static_cast<float>(ray.direction.z * step);
  return r;
}

}  // namespace stereobs::render
