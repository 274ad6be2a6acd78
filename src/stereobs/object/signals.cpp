#include "stereobs/object/signals.h"

#include <algorithm>
#include <cmath>

#include "stereobs/core/portable_math.h"

namespace stereobs::object {
namespace {

VoxelBox BoxAround(const std::array<double, 3>& c, double radius, const Extent3& e) {
  const std::array<int64_t, 3> n = {e.nx, e.ny, e.nz};
  VoxelBox box;
  for (int a = 0; a < 3; ++a) {
    box.lo[a] = std::clamp<int64_t>(static_cast<int64_t>(std::ceil(c[a] - radius)), 0, n[a]);
    box.hi[a] = std::clamp<int64_t>(static_cast<int64_t>(std::floor(c[a] + radius)) + 1, 0, n[a]);
  }
  return box;
}

double Distance2(const std::array<double, 3>& c, int64_t i, int64_t j, int64_t k) {
  const double dx = static_cast<double>(i) - c[0], dy = static_cast<double>(j) - c[1],
               dz = static_cast<double>(k) - c[2];
  return dx * dx + dy * dy + dz * dz;
}

}  // namespace

VoxelBox SphereSignal::Support(const Extent3& extent) const {
  return BoxAround(shape_.centre, shape_.size, extent);
}

double SphereSignal::ValueAt(int64_t i, int64_t j, int64_t k) const {
  return Distance2(shape_.centre, i, j, k) <= shape_.size * shape_.size ? shape_.amplitude : 0.0;
}

VoxelBox GaussianSignal::Support(const Extent3& extent) const {
  return BoxAround(shape_.centre, kCutoffSigmas * shape_.size, extent);
}

double GaussianSignal::ValueAt(int64_t i, int64_t j, int64_t k) const {
  const double d2 = Distance2(shape_.centre, i, j, k);
  const double sigma = shape_.size, cutoff = kCutoffSigmas * sigma;
  if (d2 > cutoff * cutoff) return 0.0;
  return shape_.amplitude * PortableExp(-d2 / (2.0 * sigma * sigma));
}

VoxelBox CubeSignal::Support(const Extent3& extent) const {
  return BoxAround(shape_.centre, shape_.size, extent);
}

double CubeSignal::ValueAt(int64_t i, int64_t j, int64_t k) const {
  const auto& c = shape_.centre;
  const double h = shape_.size;
  const bool inside = std::fabs(static_cast<double>(i) - c[0]) <= h &&
                      std::fabs(static_cast<double>(j) - c[1]) <= h &&
                      std::fabs(static_cast<double>(k) - c[2]) <= h;
  return inside ? shape_.amplitude : 0.0;
}

}  // namespace stereobs::object
