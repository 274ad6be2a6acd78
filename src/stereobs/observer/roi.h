// Regions of interest: the square of pixels around the signal's projection in each eye, and
// the cube of voxels around the signal itself (the information before visualization).
#pragma once

#include <Eigen/Dense>
#include <array>
#include <cstdint>

#include "stereobs/core/image.h"
#include "stereobs/core/vec.h"
#include "stereobs/object/volume.h"
#include "stereobs/render/camera.h"
#include "stereobs/render/ray_caster.h"

namespace stereobs::observer {

// size x size pixels with top-left pixel (x0, y0).
struct Roi {
  int64_t x0 = 0, y0 = 0, size = 0;
  bool operator==(const Roi&) const = default;
};

// The ROI whose centre is nearest the continuous pixel position (px, py) (pixel c spans
// [c, c + 1)); an Error naming the eye when it does not fit in a width x height image.
Roi RoiAround(double px, double py, int64_t size, int64_t width, int64_t height, const char* eye);

// Where the observers look in each eye: the ROI around the projection (off-axis) of the signal
// centre `world` in each eye, and the one pixel window that holds both ROIs (crosstalk brings
// each eye's pixels at the other's ROI) with a row to spare above and below (the passive
// display's neighbouring rows). An Error naming the eye when a ROI does not fit in the frame.
struct EyeRegions {
  std::array<Roi, 2> roi{};                      // [left, right]
  std::array<double, 2> signal_x{}, signal_y{};  // the centre's projection, pixels
  render::PixelWindow window;
};
EyeRegions PlaceEyeRegions(int64_t roi_size, const render::StereoRig& rig, const Vec3& world);

// The ROI's pixels (in frame coordinates) of `image`, a frame or a window of one, row by row.
Eigen::VectorXd ExtractRoi(const Image<float>& image, const Roi& roi);

// A cube of size^3 voxels centred on voxel coordinates c (nearest voxel corner), x fastest.
struct VoxelCube {
  int64_t i0 = 0, j0 = 0, k0 = 0, size = 0;
};
VoxelCube CubeAround(const std::array<double, 3>& centre, int64_t size, const Extent3& extent);
// The cube's voxels (in whole-volume coordinates) of `volume`, a whole volume or a region.
Eigen::VectorXd ExtractCube(const object::Volume& volume, const VoxelCube& cube);

}  // namespace stereobs::observer
