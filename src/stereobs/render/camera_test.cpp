#include "stereobs/render/camera.h"

#include <gtest/gtest.h>

#include <cmath>

namespace stereobs::render {
namespace {

RigParams Params(double e = 80, double f = 768) {
  RigParams p;
  p.width = 200;
  p.height = 100;
  p.fov_y = Radians(24);
  p.eye_separation = e;
  p.focal_distance = f;
  return p;
}

TEST(Camera, projection_matrix_is_perspective_fov_lh) {
  const Mat4 m = PerspectiveFovLH(Radians(90), 2.0, 1.0, 11.0);
  EXPECT_NEAR(m.m[1][1], 1.0, 1e-15);   // cot(45 deg)
  EXPECT_NEAR(m.m[0][0], 0.5, 1e-15);   // yScale / aspect
  EXPECT_NEAR(m.m[2][2], 1.1, 1e-15);   // zf / (zf - zn)
  EXPECT_NEAR(m.m[3][2], -1.1, 1e-15);  // -zn zf / (zf - zn)
  EXPECT_EQ(m.m[2][3], 1.0);
  // Near and far planes map to depth 0 and 1.
  const auto near = m.Transform({0, 0, 1, 1}), far = m.Transform({0, 0, 11, 1});
  EXPECT_NEAR(near[2] / near[3], 0.0, 1e-15);
  EXPECT_NEAR(far[2] / far[3], 1.0, 1e-15);
}

TEST(Camera, every_pixel_ray_projects_back_to_its_own_pixel_centre) {
  const StereoRig rig(Params());
  for (const Camera& cam : {rig.OffAxisEye(Eye::kLeft), rig.OffAxisEye(Eye::kRight),
                            rig.ParallelEye(Eye::kLeft), rig.Mono()}) {
    for (int64_t y = 0; y < cam.height(); y += 7) {
      for (int64_t x = 0; x < cam.width(); x += 5) {
        const double px = static_cast<double>(x) + 0.5, py = static_cast<double>(y) + 0.5;
        const Ray ray = cam.PixelRay(px, py);
        EXPECT_NEAR(Length(ray.direction), 1.0, 1e-15);
        for (double t : {10.0, 700.0, 1500.0}) {
          const auto p = cam.Project(ray.origin + ray.direction * t);
          ASSERT_NEAR(p[0], px, 1e-9);
          ASSERT_NEAR(p[1], py, 1e-9);
        }
      }
    }
  }
}

TEST(Camera, image_rows_go_down_and_columns_right) {
  const Camera cam = StereoRig(Params()).Mono();
  const Ray top_left = cam.PixelRay(0.5, 0.5);
  EXPECT_LT(top_left.direction.x, 0);
  EXPECT_GT(top_left.direction.y, 0);
  EXPECT_GT(top_left.direction.z, 0);
}

TEST(StereoRig, points_on_the_zero_parallax_plane_project_to_the_same_pixel) {
  RigParams p = Params();
  p.convergence_z = 20;
  const StereoRig rig(p);
  const Camera l = rig.OffAxisEye(Eye::kLeft), r = rig.OffAxisEye(Eye::kRight);
  for (const Vec3& q : {Vec3{0, 0, 20}, Vec3{37.5, -12, 20}, Vec3{-80, 30, 20}}) {
    const auto a = l.Project(q), b = r.Project(q);
    EXPECT_NEAR(a[0], b[0], 1e-9);
    EXPECT_NEAR(a[1], b[1], 1e-9);
  }
}

TEST(StereoRig, disparity_off_the_plane_is_delta_times_one_minus_f_over_depth) {
  const StereoRig rig(Params());
  const Camera l = rig.OffAxisEye(Eye::kLeft), r = rig.OffAxisEye(Eye::kRight);
  const double f = 768, delta = rig.Delta();
  for (double z : {-128.0, -40.0, 60.0, 128.0}) {
    const Vec3 q{15, -7, z};
    const double depth = z + f;  // from the eyes' plane z = -f
    const auto a = l.Project(q), b = r.Project(q);
    EXPECT_NEAR(b[0] - a[0], delta * (1 - f / depth), 1e-9) << z;
    EXPECT_NEAR(a[1], b[1], 1e-9);  // no vertical parallax
  }
  // Nearer than the plane: crossed (negative) disparity.
  EXPECT_LT(r.Project({0, 0, -100})[0] - l.Project({0, 0, -100})[0], 0);
}

TEST(StereoRig, delta_and_stereo_angle_follow_eq_10) {
  const StereoRig rig(Params(80, 768));
  const double theta = rig.HorizontalFov();
  EXPECT_NEAR(std::tan(theta / 2), 2 * std::tan(Radians(12)), 1e-15);  // aspect 2
  EXPECT_NEAR(rig.Delta(), 80 * 200 / (2 * 768 * std::tan(theta / 2)), 1e-12);
  EXPECT_NEAR(rig.StereoAngle(), 2 * std::atan(80.0 / (2 * 768)), 1e-15);
  EXPECT_EQ(StereoRig(Params(0)).Delta(), 0.0);
}

TEST(StereoRig, parallel_eye_is_off_axis_eye_shifted_by_delta) {
  // Choose e so that delta is exactly 10 pixels.
  RigParams p = Params();
  p.eye_separation = 10 * 2 * p.focal_distance * std::tan(StereoRig(p).HorizontalFov() / 2) /
                     static_cast<double>(p.width);
  const StereoRig rig(p);
  ASSERT_NEAR(rig.Delta(), 10, 1e-9);
  const Camera off = rig.OffAxisEye(Eye::kLeft), par = rig.ParallelEye(Eye::kLeft);
  EXPECT_EQ(par.width(), p.width + 10);
  for (double x : {0.5, 57.5, 199.5}) {
    const Ray a = off.PixelRay(x, 33.5), b = par.PixelRay(x + 10, 33.5);
    EXPECT_NEAR(a.direction.x, b.direction.x, 1e-14);
    EXPECT_NEAR(a.direction.y, b.direction.y, 1e-14);
  }
  const Camera off_r = rig.OffAxisEye(Eye::kRight), par_r = rig.ParallelEye(Eye::kRight);
  const Ray a = off_r.PixelRay(120.5, 3.5), b = par_r.PixelRay(120.5, 3.5);
  EXPECT_NEAR(a.direction.x, b.direction.x, 1e-14);
}

}  // namespace
}  // namespace stereobs::render
