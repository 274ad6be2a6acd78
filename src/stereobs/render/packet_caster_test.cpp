#include "stereobs/render/packet_caster.h"

#include <gtest/gtest.h>
#include <hwy/targets.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "stereobs/core/parallel.h"
#include "stereobs/render/camera.h"
#include "stereobs/render/volume_sampler.h"
#include "stereobs/render/voxel_ray.h"

namespace stereobs::render {
namespace {

// Distinct voxel values in a volume with unequal sides, so that a stride mixed up shows.
Grid3<uint8_t> Ramp(Extent3 e) {
  Grid3<uint8_t> g(e);
  for (int64_t k = 0; k < e.nz; ++k)
    for (int64_t j = 0; j < e.ny; ++j)
      for (int64_t i = 0; i < e.nx; ++i)
        g(i, j, k) = static_cast<uint8_t>((7 * i + 31 * j + 101 * k) % 251);
  return g;
}

TEST(CornerWords, each_word_holds_its_voxel_and_the_next_in_y_z_and_both) {
  // Sizes that leave partial SIMD blocks; more than one chunk of the parallel build.
  for (const Extent3 e : {Extent3{5, 3, 4}, Extent3{37, 29, 70}}) {
    const auto padded = std::get<PaddedGrid<uint8_t>>(Pad(object::Volume(Ramp(e))));
    ASSERT_FALSE(padded.corners.empty());
    const auto& d = padded.data;
    const size_t sy = static_cast<size_t>(e.nx + 2), sz = sy * static_cast<size_t>(e.ny + 2);
    ASSERT_EQ(padded.corners.size(), d.size() + 1);
    size_t checked = 0;
    for (size_t p = 0; p + sy + sz < d.size(); ++p, ++checked) {
      uint8_t b[4];
      std::memcpy(b, &padded.corners[p], 4);
      ASSERT_EQ(b[0], d[p]) << p;
      ASSERT_EQ(b[1], d[p + sz]) << p;
      ASSERT_EQ(b[2], d[p + sy]) << p;
      ASSERT_EQ(b[3], d[p + sy + sz]) << p;
    }
    EXPECT_EQ(checked, d.size() - sy - sz);
  }
}

TEST(CornerWords, are_the_same_on_one_and_two_threads) {
  const object::Volume v(Ramp({300, 40, 30}));  // several chunks of 65536 words
  std::vector<uint32_t, LargeAllocator<uint32_t>> one, two;
  {
    ThreadLimit limit(1);
    one = std::get<PaddedGrid<uint8_t>>(Pad(v)).corners;
  }
  {
    ThreadLimit limit(2);
    two = std::get<PaddedGrid<uint8_t>>(Pad(v)).corners;
  }
  EXPECT_TRUE(one == two);
}

TEST(CornerWords, are_left_out_when_not_asked_for) {
  const object::Volume v(Ramp({4, 4, 4}));
  EXPECT_TRUE(std::get<PaddedGrid<uint8_t>>(Pad(v, false)).corners.empty());
}

TEST(VolumeSampler, floor_is_exact_next_to_whole_numbers) {
  // Rounding u + 1 would put these in the next cell up.
  const float below_one = std::nextafter(1.0f, 0.0f), below_zero = -1e-9f;
  EXPECT_EQ(VolumeSampler<uint8_t>::Floor(below_one), 0);
  EXPECT_EQ(VolumeSampler<uint8_t>::Floor(below_zero), -1);
  EXPECT_EQ(VolumeSampler<uint8_t>::Floor(-0.5f), -1);
  EXPECT_EQ(VolumeSampler<uint8_t>::Floor(0.0f), 0);
  EXPECT_EQ(VolumeSampler<uint8_t>::Floor(254.99998f), 254);
  EXPECT_EQ(VolumeSampler<uint8_t>::Floor(255.0f), 255);
}

}  // namespace
}  // namespace stereobs::render

namespace stereobs::render {
namespace {

// Every pixel's ray from SetUpRays against ToVoxelRay(PixelRay(...)), field by field.
void ExpectSameRays(const Camera& camera, const Extent3& e, double step) {
  const RaySetup setup = RaySetupFor(camera, e, step);
  int64_t hits = 0, misses = 0;
  std::vector<VoxelRay> rays(static_cast<size_t>(camera.width()));
  for (int64_t y = 0; y < camera.height(); ++y) {
    SetUpRays(setup, 0, y, rays.size(), rays.data());
    for (int64_t x = 0; x < camera.width(); ++x) {
      VoxelRay got = rays[static_cast<size_t>(x)];
      const Ray ray = camera.PixelRay(static_cast<double>(x) + 0.5, static_cast<double>(y) + 0.5);
      if (got.n < 0) got = ToVoxelRay(ray, e, step);  // left to the scalar functions
      const VoxelRay want = ToVoxelRay(ray, e, step);
      ASSERT_EQ(got.n, want.n) << x << " " << y;
      ASSERT_EQ(got.u, want.u) << x << " " << y;
      ASSERT_EQ(got.v, want.v);
      ASSERT_EQ(got.w, want.w);
      ASSERT_EQ(got.du, want.du);
      ASSERT_EQ(got.dv, want.dv);
      ASSERT_EQ(got.dw, want.dw);
      (want.n > 0 ? hits : misses)++;
    }
  }
  EXPECT_GT(hits, 0);
  EXPECT_GT(misses, 0);  // the image reaches past the volume
}

TEST(SetUpRays, give_the_scalar_rays_bit_for_bit_on_every_target) {
  RigParams p;
  p.width = 61;  // partial SIMD lanes
  p.height = 40;
  p.fov_y = Radians(40);
  p.focal_distance = 120;
  p.eye_separation = 24;
  const StereoRig rig(p);
  const Extent3 e{48, 40, 56};
  const int64_t supported = hwy::SupportedTargets();
  int tried = 0;
  for (int64_t target = 1; target != 0 && target <= supported; target <<= 1) {
    if ((supported & target) == 0) continue;
    hwy::SetSupportedTargetsForTest(target);
    for (const Camera& camera : {rig.OffAxisEye(Eye::kLeft), rig.OffAxisEye(Eye::kRight),
                                 rig.ParallelEye(Eye::kLeft), rig.Mono()}) {
      ExpectSameRays(camera, e, 0.25);
      ExpectSameRays(camera, e, 0.7);
    }
    ++tried;
  }
  hwy::SetSupportedTargetsForTest(0);
  EXPECT_GE(tried, 2);
}

TEST(SetUpRays, leave_rays_parallel_to_a_face_to_the_scalar_functions) {
  // An even width with no shift puts no pixel centre on the axis, but a shift of exactly one
  // pixel's NDC offset does: that column's rays have dx = 0.
  const int64_t w = 16;
  const Camera camera({0, 0, -100}, Radians(30), w, w, 1.0 / static_cast<double>(w));
  const Extent3 e{20, 20, 20};
  const RaySetup setup = RaySetupFor(camera, e, 0.25);
  std::vector<VoxelRay> rays(static_cast<size_t>(w));
  SetUpRays(setup, 0, 3, rays.size(), rays.data());
  int64_t scalar = 0;
  for (const VoxelRay& r : rays) scalar += r.n < 0;
  EXPECT_EQ(scalar, 1);
  ExpectSameRays(camera, e, 0.25);
}

}  // namespace
}  // namespace stereobs::render
