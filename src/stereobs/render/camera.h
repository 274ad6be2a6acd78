// Cameras and the stereo rig of the visualization operator S_g.
//
// View space is left-handed as in DirectX/XNA: x right, y up, cameras look along +z. World units
// are voxels with the volume's centre at the origin. Pixel coordinates are continuous, pixel
// (c, r) covering [c, c+1) x [r, r+1) with row 0 at the top; its centre is (c + 1/2, r + 1/2).
//
//   StereoRig rig(params);
//   Camera left = rig.OffAxisEye(Eye::kLeft);
//   Ray ray = left.PixelRay(10.5, 20.5);
//   auto [px, py] = left.Project(ray.origin + ray.direction * 100.0);   // (10.5, 20.5)
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "stereobs/core/vec.h"

namespace stereobs::render {

struct Ray {
  Vec3 origin;
  Vec3 direction;  // unit length
};

// The paper's projection (eq 11-12), Direct3D's PerspectiveFovLH: yScale = cot(fov_y / 2),
// xScale = yScale / aspect, z mapped to [0, 1] between near_z and far_z, w = z.
Mat4 PerspectiveFovLH(double fov_y, double aspect, double near_z, double far_z);

class Camera {
 public:
  // An eye at `eye` looking along +z with a vertical field of view fov_y (radians) over
  // `height` pixels. ndc_shift_x moves the frustum sideways (D3D's off-centre projection):
  // 0 for a symmetric frustum; an off-axis stereo eye at x_e uses x_e xScale / f.
  Camera(Vec3 eye, double fov_y, int64_t width, int64_t height, double ndc_shift_x = 0,
         double near_z = 1.0, double far_z = 1e5);

  // The ray from the eye through pixel coordinates (px, py).
  Ray PixelRay(double px, double py) const;
  // Pixel coordinates of a world point in front of the eye.
  std::array<double, 2> Project(const Vec3& p) const;

  const Vec3& eye() const { return eye_; }
  const Mat4& projection() const { return projection_; }
  int64_t width() const { return width_; }
  int64_t height() const { return height_; }

 private:
  Vec3 eye_;
  int64_t width_, height_;
  Mat4 projection_;
};

enum class Eye { kLeft, kRight };
enum class StereoMethod { kOffAxis, kParallelTrim };

StereoMethod ParseStereoMethod(const std::string& name);  // "off_axis", "parallel_trim"
std::string StereoMethodName(StereoMethod m);

struct RigParams {
  int64_t width = 256, height = 256;  // pixels per eye
  double fov_y = Radians(24.0);       // vertical field of view of each eye's image
  double focal_distance = 768;        // f: eyes to the plane of zero parallax, voxels
  double convergence_z = 0;           // world z of the plane of zero parallax
  double eye_separation = 80;         // e, voxels; 0 is a mono camera
  StereoMethod method = StereoMethod::kOffAxis;
};

// Two eyes at x = -e/2 and +e/2, z = convergence_z - f, both imaging the same screen rectangle
// on the plane of zero parallax.
class StereoRig {
 public:
  explicit StereoRig(const RigParams& params);

  const RigParams& params() const { return params_; }
  // The horizontal field of view theta matching the image width: tan(theta/2) = aspect
  // tan(fov_y / 2).
  double HorizontalFov() const;
  // eq 10: delta = e w / (2 f tan(theta / 2)), the pixels parallel + trim removes from each eye.
  double Delta() const;
  // 2 atan(e / (2 f)).
  double StereoAngle() const;
  Vec3 EyePosition(Eye eye) const;

  // Method 1: each eye's asymmetric frustum through the shared screen rectangle (exact).
  Camera OffAxisEye(Eye eye) const;
  // Method 2 (the paper's Fig. 2): a symmetric frustum delta pixels wider at the same pixel
  // pitch; the left image then drops its first delta columns, the right its last delta.
  Camera ParallelEye(Eye eye) const;
  // The camera midway between the eyes (the 2D view through the same screen).
  Camera Mono() const;

 private:
  RigParams params_;
};

}  // namespace stereobs::render
