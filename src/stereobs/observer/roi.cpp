#include "stereobs/observer/roi.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "stereobs/core/check.h"
#include "stereobs/core/error.h"

namespace stereobs::observer {

Roi RoiAround(double px, double py, int64_t size, int64_t width, int64_t height, const char* eye) {
  STEREOBS_CHECK_GT(size, 0);
  const Roi roi{static_cast<int64_t>(std::llround(px - static_cast<double>(size) / 2)),
                static_cast<int64_t>(std::llround(py - static_cast<double>(size) / 2)), size};
  if (roi.x0 < 0 || roi.y0 < 0 || roi.x0 + size > width || roi.y0 + size > height)
    throw Error("the " + std::to_string(size) + " x " + std::to_string(size) + " region of " +
                "interest around the signal's projection in the " + eye + " eye (pixel " +
                std::to_string(px) + ", " + std::to_string(py) + ") does not fit in the " +
                std::to_string(width) + " x " + std::to_string(height) +
                " image; move the signal (signal.offset_x, signal.offset_y) or shrink "
                "observer.roi_size");
  return roi;
}

EyeRegions PlaceEyeRegions(int64_t size, const render::StereoRig& rig, const Vec3& world) {
  const render::RigParams& p = rig.params();
  EyeRegions r;
  const char* names[2] = {"left", "right"};
  for (int eye = 0; eye < 2; ++eye) {
    const auto at =
        rig.OffAxisEye(eye == 0 ? render::Eye::kLeft : render::Eye::kRight).Project(world);
    r.signal_x[eye] = at[0];
    r.signal_y[eye] = at[1];
    r.roi[eye] = RoiAround(at[0], at[1], size, p.width, p.height, names[eye]);
  }
  const int64_t x0 = std::min(r.roi[0].x0, r.roi[1].x0),
                y0 = std::max<int64_t>(0, std::min(r.roi[0].y0, r.roi[1].y0) - 1);
  const int64_t x1 = std::max(r.roi[0].x0, r.roi[1].x0) + size;
  const int64_t y1 = std::min<int64_t>(p.height, std::max(r.roi[0].y0, r.roi[1].y0) + size + 1);
  r.window = {x0, y0, x1 - x0, y1 - y0};
  return r;
}

Eigen::VectorXd ExtractRoi(const Image<float>& image, const Roi& roi) {
  const int64_t x0 = roi.x0 - image.x0(), y0 = roi.y0 - image.y0();
  STEREOBS_CHECK(x0 >= 0 && y0 >= 0 && x0 + roi.size <= image.width() &&
                 y0 + roi.size <= image.height());
  Eigen::VectorXd v(roi.size * roi.size);
  for (int64_t y = 0; y < roi.size; ++y)
    for (int64_t x = 0; x < roi.size; ++x) v[y * roi.size + x] = image(x0 + x, y0 + y);
  return v;
}

VoxelCube CubeAround(const std::array<double, 3>& c, int64_t size, const Extent3& e) {
  const auto start = [&](double centre, int64_t n) {
    const int64_t s =
        static_cast<int64_t>(std::llround(centre - static_cast<double>(size - 1) / 2));
    if (s < 0 || s + size > n)
      throw Error("the " + std::to_string(size) +
                  "^3 voxel region of interest around the "
                  "signal does not fit in the volume; shrink observer.volume_roi_size");
    return s;
  };
  return {start(c[0], e.nx), start(c[1], e.ny), start(c[2], e.nz), size};
}

Eigen::VectorXd ExtractCube(const object::Volume& volume, const VoxelCube& c) {
  Eigen::VectorXd v(c.size * c.size * c.size);
  std::visit(
      [&](const auto& g) {
        const int64_t i0 = c.i0 - g.origin()[0], j0 = c.j0 - g.origin()[1],
                      k0 = c.k0 - g.origin()[2];
        const Extent3& e = g.extent();
        STEREOBS_CHECK(i0 >= 0 && j0 >= 0 && k0 >= 0 && i0 + c.size <= e.nx &&
                       j0 + c.size <= e.ny && k0 + c.size <= e.nz);
        int64_t n = 0;
        for (int64_t k = 0; k < c.size; ++k)
          for (int64_t j = 0; j < c.size; ++j)
            for (int64_t i = 0; i < c.size; ++i)
              v[n++] = static_cast<double>(g(i0 + i, j0 + j, k0 + k));
      },
      volume);
  return v;
}

}  // namespace stereobs::observer
