// The signals: sphere, Gaussian blob, cube. Each is centred at a point in voxel coordinates
// (voxel centres at integers). The sphere and the cube are evaluated at voxel centres, or with
// partial volume: each voxel holds the amplitude times the fraction of its volume inside the
// shape. Sampled at centres, their voxels switch on and off as the shape moves, so the image
// has no derivative in the shape's position; with partial volume it changes continuously (the
// estimation task needs that). The Gaussian is smooth as sampled.
#pragma once

#include <array>
#include <vector>

#include "stereobs/object/signal.h"

namespace stereobs::object {

struct SignalShape {
  std::array<double, 3> centre{};  // voxel coordinates
  double amplitude = 0;
  double size = 0;              // sphere: radius; Gaussian: sigma; cube: half of the edge length
  bool partial_volume = false;  // sphere and cube: the fraction of each voxel inside
};

// s = A where |r - c| <= radius, 0 elsewhere; with partial volume, A times the fraction of the
// voxel inside the ball. The fraction is exact along depth (z) and a kPartialVolumeNodes^2
// midpoint rule across (x, y): within 0.005 of the exact fraction in every voxel, the ball's
// volume within 5e-4 (tested), and a continuous function of the centre, using only IEEE
// arithmetic and sqrt (the same bits on every machine).
class SphereSignal final : public Signal {
 public:
  static constexpr int kPartialVolumeNodes = 16;
  explicit SphereSignal(const SignalShape& shape);
  VoxelBox Support(const Extent3& extent) const override;
  double ValueAt(int64_t i, int64_t j, int64_t k) const override;
  std::array<double, 3> Centre() const override { return shape_.centre; }
  std::string Name() const override { return "sphere"; }

 private:
  SignalShape shape_;
  // With partial volume: the fractions over box_ (unclamped), x fastest.
  VoxelBox box_;
  std::vector<double> fraction_;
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

// s = A where |x - cx|, |y - cy|, |z - cz| <= half edge, 0 elsewhere (axis aligned); with
// partial volume, A times the voxel's overlap with the cube, exactly (a product of three
// interval overlaps).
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
