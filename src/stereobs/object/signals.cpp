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

// The length of [v - 1/2, v + 1/2] inside [lo, hi].
double Overlap(int64_t v, double lo, double hi) {
  const double a = static_cast<double>(v) - 0.5, b = static_cast<double>(v) + 0.5;
  return std::max(0.0, std::min(b, hi) - std::max(a, lo));
}

}  // namespace

SphereSignal::SphereSignal(const SignalShape& shape) : shape_(shape) {
  if (!shape_.partial_volume) return;
  const auto& c = shape_.centre;
  const double r = shape_.size;
  // The voxels that meet the open ball.
  for (int a = 0; a < 3; ++a) {
    box_.lo[a] = static_cast<int64_t>(std::floor(c[a] - r - 0.5)) + 1;
    box_.hi[a] = static_cast<int64_t>(std::ceil(c[a] + r + 0.5));
  }
  const int64_t nx = box_.hi[0] - box_.lo[0], ny = box_.hi[1] - box_.lo[1],
                nz = box_.hi[2] - box_.lo[2];
  fraction_.assign(static_cast<size_t>(nx * ny * nz), 0.0);
  constexpr int q = kPartialVolumeNodes;
  const double weight = 1.0 / (q * q);
  std::vector<double> partial(static_cast<size_t>(nz));
  std::vector<int64_t> covered(static_cast<size_t>(nz + 1));  // nodes whose chord spans voxel k
  for (int64_t j = 0; j < ny; ++j)
    for (int64_t i = 0; i < nx; ++i) {
      std::fill(partial.begin(), partial.end(), 0.0);
      std::fill(covered.begin(), covered.end(), 0);
      for (int a = 0; a < q; ++a)
        for (int b = 0; b < q; ++b) {
          const double x = static_cast<double>(box_.lo[0] + i) + (a + 0.5) / q - 0.5 - c[0];
          const double y = static_cast<double>(box_.lo[1] + j) + (b + 0.5) / q - 0.5 - c[1];
          const double w2 = r * r - x * x - y * y;
          if (!(w2 > 0)) continue;
          // This node's chord through the ball, [z0, z1], exactly: the end voxels get their
          // part of it, those between all of it.
          const double w = std::sqrt(w2), z0 = c[2] - w, z1 = c[2] + w;
          const int64_t ka = std::clamp<int64_t>(
                            static_cast<int64_t>(std::floor(z0 + 0.5)) - box_.lo[2], 0, nz - 1),
                        kb = std::clamp<int64_t>(
                            static_cast<int64_t>(std::floor(z1 + 0.5)) - box_.lo[2], 0, nz - 1);
          const double za = static_cast<double>(box_.lo[2] + ka),
                       zb = static_cast<double>(box_.lo[2] + kb);
          if (ka == kb) {
            partial[static_cast<size_t>(ka)] += z1 - z0;
            continue;
          }
          partial[static_cast<size_t>(ka)] += za + 0.5 - z0;
          partial[static_cast<size_t>(kb)] += z1 - (zb - 0.5);
          ++covered[static_cast<size_t>(ka + 1)];
          --covered[static_cast<size_t>(kb)];
        }
      int64_t run = 0;
      for (int64_t k = 0; k < nz; ++k) {
        run += covered[static_cast<size_t>(k)];
        fraction_[static_cast<size_t>(i + nx * (j + ny * k))] =
            (static_cast<double>(run) + partial[static_cast<size_t>(k)]) * weight;
      }
    }
}

VoxelBox SphereSignal::Support(const Extent3& extent) const {
  if (!shape_.partial_volume) return BoxAround(shape_.centre, shape_.size, extent);
  VoxelBox box = box_;
  const std::array<int64_t, 3> n = {extent.nx, extent.ny, extent.nz};
  for (int a = 0; a < 3; ++a) {
    box.lo[a] = std::clamp<int64_t>(box.lo[a], 0, n[a]);
    box.hi[a] = std::clamp<int64_t>(box.hi[a], 0, n[a]);
  }
  return box;
}

double SphereSignal::ValueAt(int64_t i, int64_t j, int64_t k) const {
  if (shape_.partial_volume) {
    if (!box_.Contains(i, j, k)) return 0.0;
    const int64_t nx = box_.hi[0] - box_.lo[0], ny = box_.hi[1] - box_.lo[1];
    return shape_.amplitude *
           fraction_[static_cast<size_t>((i - box_.lo[0]) +
                                         nx * ((j - box_.lo[1]) + ny * (k - box_.lo[2])))];
  }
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
  return BoxAround(shape_.centre, shape_.size + (shape_.partial_volume ? 0.5 : 0.0), extent);
}

double CubeSignal::ValueAt(int64_t i, int64_t j, int64_t k) const {
  const auto& c = shape_.centre;
  const double h = shape_.size;
  if (shape_.partial_volume)
    return shape_.amplitude * Overlap(i, c[0] - h, c[0] + h) * Overlap(j, c[1] - h, c[1] + h) *
           Overlap(k, c[2] - h, c[2] + h);
  const bool inside = std::fabs(static_cast<double>(i) - c[0]) <= h &&
                      std::fabs(static_cast<double>(j) - c[1]) <= h &&
                      std::fabs(static_cast<double>(k) - c[2]) <= h;
  return inside ? shape_.amplitude : 0.0;
}

}  // namespace stereobs::object
