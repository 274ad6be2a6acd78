// The signals: sphere, Gaussian blob, cube. Each is centred at a point in voxel coordinates
// (voxel centres at integers) and evaluated at voxel centres.
#pragma once

#include <array>

#include "stereobs/object/signal.h"

namespace stereobs::object {

struct SignalShape {
  std::array<double, 3> centre{};  // voxel coordinates
  double amplitude = 0;
  double size = 0;  // sphere: radius; Gaussian: sigma; cube: half of the edge length
};

// s = A where |r - c| <= radius, 0 elsewhere.
class SphereSignal final : public Signal {
 public:
  explicit SphereSignal(const SignalShape& shape) : shape_(shape) {}
  VoxelBox Support(const Extent3& extent) const override;
  double ValueAt(int64_t i, int64_t j, int64_t k) const override;
  std::array<double, 3> Centre() const override { return shape_.centre; }
  std::string Name() const override { return "sphere"; }

 private:
  SignalShape shape_;
};

// s = A exp(-|r - c|^2 / (2 sigma^2)), cut off beyond 6 sigma (a relative value of 1.5e-8).
class GaussianSignal final : public Signal {
 public:
  static constexpr double kCutoffSigmas = 6.0;
  explicit GaussianSignal(const SignalShape& shape) : shape_(shape) {}
  VoxelBox Support(const Extent3& extent) const override;
  double ValueAt(int64_t i, int64_t j, int64_t k) const override;
  std::array<double, 3> Centre() const override { return shape_.centre; }
  std::string Name() const override { return "gaussian"; }

 private:
  SignalShape shape_;
};

// s = A where |x - cx|, |y - cy|, |z - cz| <= half edge, 0 elsewhere (axis aligned).
class CubeSignal final : public Signal {
 public:
  explicit CubeSignal(const SignalShape& shape) : shape_(shape) {}
  VoxelBox Support(const Extent3& extent) const override;
  double ValueAt(int64_t i, int64_t j, int64_t k) const override;
  std::array<double, 3> Centre() const override { return shape_.centre; }
  std::string Name() const override { return "cube"; }

 private:
  SignalShape shape_;
};

}  // namespace stereobs::object
