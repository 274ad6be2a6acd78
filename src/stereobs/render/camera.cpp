#include "stereobs/render/camera.h"

#include <cmath>

#include "stereobs/core/check.h"
#include "stereobs/core/error.h"

namespace stereobs::render {

Mat4 PerspectiveFovLH(double fov_y, double aspect, double near_z, double far_z) {
  const double y_scale = 1.0 / std::tan(fov_y / 2);
  const double x_scale = y_scale / aspect;
  Mat4 p;
  p.m[0][0] = x_scale;
  p.m[1][1] = y_scale;
  p.m[2][2] = far_z / (far_z - near_z);
  p.m[2][3] = 1;
  p.m[3][2] = -near_z * far_z / (far_z - near_z);
  return p;
}

Camera::Camera(Vec3 eye, double fov_y, int64_t width, int64_t height, double ndc_shift_x,
               double near_z, double far_z)
    : eye_(eye), width_(width), height_(height) {
  STEREOBS_CHECK(width > 0 && height > 0 && fov_y > 0 && fov_y < M_PI);
  projection_ = PerspectiveFovLH(fov_y, static_cast<double>(width) / static_cast<double>(height),
                                 near_z, far_z);
  // D3D's off-centre projection puts the shift in row 2: ndc_x = (x xScale + z shift) / z.
  projection_.m[2][0] = ndc_shift_x;
}

Ray Camera::PixelRay(double px, double py) const {
  const double ndc_x = 2.0 * px / static_cast<double>(width_) - 1.0;
  const double ndc_y = 1.0 - 2.0 * py / static_cast<double>(height_);
  // Invert the projection on the plane z = 1 of view space: ndc = (x xScale + shift, y yScale).
  const auto& m = projection_.m;
  const Vec3 d{(ndc_x - m[2][0]) / m[0][0], ndc_y / m[1][1], 1.0};
  return {eye_, d * (1.0 / Length(d))};
}

std::array<double, 2> Camera::Project(const Vec3& p) const {
  const Vec3 v = p - eye_;  // view space: the eye looks along +z, no rotation
  const auto clip = projection_.Transform({v.x, v.y, v.z, 1.0});
  const double ndc_x = clip[0] / clip[3], ndc_y = clip[1] / clip[3];
  return {(ndc_x + 1.0) * 0.5 * static_cast<double>(width_),
          (1.0 - ndc_y) * 0.5 * static_cast<double>(height_)};
}

StereoMethod ParseStereoMethod(const std::string& name) {
  if (name == "off_axis") return StereoMethod::kOffAxis;
  if (name == "parallel_trim") return StereoMethod::kParallelTrim;
  throw Error("unknown stereo method '" + name + "' (valid: off_axis, parallel_trim)");
}

std::string StereoMethodName(StereoMethod m) {
  return m == StereoMethod::kOffAxis ? "off_axis" : "parallel_trim";
}

StereoRig::StereoRig(const RigParams& params) : params_(params) {
  STEREOBS_CHECK(params.focal_distance > 0 && params.eye_separation >= 0);
}

double StereoRig::HorizontalFov() const {
  const double aspect = static_cast<double>(params_.width) / static_cast<double>(params_.height);
  return 2 * std::atan(aspect * std::tan(params_.fov_y / 2));
}

double StereoRig::Delta() const {
  return params_.eye_separation * static_cast<double>(params_.width) /
         (2 * params_.focal_distance * std::tan(HorizontalFov() / 2));
}

double StereoRig::StereoAngle() const {
  return 2 * std::atan(params_.eye_separation / (2 * params_.focal_distance));
}

Vec3 StereoRig::EyePosition(Eye eye) const {
  const double half = params_.eye_separation / 2;
  return {eye == Eye::kLeft ? -half : half, 0.0, params_.convergence_z - params_.focal_distance};
}

Camera StereoRig::OffAxisEye(Eye eye) const {
  const Vec3 position = EyePosition(eye);
  // x_screen = x_e + x f / z must map to the shared rectangle: ndc = x xScale / z + x_e xScale / f.
  const double aspect = static_cast<double>(params_.width) / static_cast<double>(params_.height);
  const double x_scale = 1.0 / (std::tan(params_.fov_y / 2) * aspect);
  return Camera(position, params_.fov_y, params_.width, params_.height,
                position.x * x_scale / params_.focal_distance);
}

Camera StereoRig::ParallelEye(Eye eye) const {
  const int64_t delta = static_cast<int64_t>(std::llround(Delta()));
  // Same vertical fov and pixel pitch, delta more columns.
  return Camera(EyePosition(eye), params_.fov_y, params_.width + delta, params_.height);
}

Camera StereoRig::Mono() const {
  return Camera({0.0, 0.0, params_.convergence_z - params_.focal_distance}, params_.fov_y,
                params_.width, params_.height);
}

}  // namespace stereobs::render
