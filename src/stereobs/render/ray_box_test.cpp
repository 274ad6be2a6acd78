#include "stereobs/render/ray_box.h"

#include <gtest/gtest.h>

#include <cmath>

namespace stereobs::render {
namespace {

const Box kBox = VolumeBox(4, 4, 4);  // [-2, 2]^3

Ray R(Vec3 o, Vec3 d) { return {o, d * (1.0 / Length(d))}; }

TEST(RayBox, axis_ray_through_the_centre_enters_and_exits_the_faces) {
  const Interval i = IntersectBox(R({0, 0, -10}, {0, 0, 1}), kBox);
  ASSERT_TRUE(i.hit);
  EXPECT_EQ(i.enter, 8);
  EXPECT_EQ(i.exit, 12);
}

TEST(RayBox, diagonal_ray_has_the_diagonal_chord) {
  const Interval i = IntersectBox(R({-3, -3, -3}, {1, 1, 1}), kBox);
  ASSERT_TRUE(i.hit);
  EXPECT_NEAR(i.exit - i.enter, 4 * std::sqrt(3.0), 1e-12);
}

TEST(RayBox, ray_parallel_to_a_face_inside_its_slab_hits) {
  const Interval i = IntersectBox(R({1.5, -1.0, -5}, {0, 0, 1}), kBox);
  ASSERT_TRUE(i.hit);
  EXPECT_EQ(i.exit - i.enter, 4);
}

TEST(RayBox, ray_parallel_to_a_face_outside_its_slab_misses) {
  EXPECT_FALSE(IntersectBox(R({2.5, 0, -5}, {0, 0, 1}), kBox).hit);
  EXPECT_FALSE(IntersectBox(R({0, -2.01, -5}, {0, 0, 1}), kBox).hit);
}

TEST(RayBox, ray_lying_in_a_face_plane_grazes_it) {
  // Origin exactly on the plane x = 2 with a zero x direction: 0 * inf must not poison it.
  const Interval i = IntersectBox(R({2, 0, -5}, {0, 0, 1}), kBox);
  ASSERT_TRUE(i.hit);
  EXPECT_EQ(i.enter, 3);
  EXPECT_EQ(i.exit, 7);
}

TEST(RayBox, origin_on_a_face_starts_at_zero) {
  const Interval i = IntersectBox(R({0, 0, -2}, {0, 0, 1}), kBox);
  ASSERT_TRUE(i.hit);
  EXPECT_EQ(i.enter, 0);
  EXPECT_EQ(i.exit, 4);
}

TEST(RayBox, origin_inside_starts_at_zero) {
  const Interval i = IntersectBox(R({0, 0, 0}, {1, 0, 0}), kBox);
  ASSERT_TRUE(i.hit);
  EXPECT_EQ(i.enter, 0);
  EXPECT_EQ(i.exit, 2);
}

TEST(RayBox, rays_that_miss_or_point_away_miss) {
  EXPECT_FALSE(IntersectBox(R({0, 0, -10}, {0, 0, -1}), kBox).hit);  // behind the origin
  EXPECT_FALSE(IntersectBox(R({0, 5, -10}, {0, 0, 1}), kBox).hit);
  EXPECT_FALSE(IntersectBox(R({-10, 0, -10}, {1, 0, 0.01}), kBox).hit);  // passes in front
  EXPECT_FALSE(IntersectBox(R({-3, 3, 0}, {1, 0.2, 0}), kBox).hit);
}

TEST(RayBox, negative_direction_components_work) {
  const Interval i = IntersectBox(R({3, 3, 0}, {-1, -1, 0}), kBox);
  ASSERT_TRUE(i.hit);
  EXPECT_NEAR(i.exit - i.enter, 4 * std::sqrt(2.0), 1e-12);
}

}  // namespace
}  // namespace stereobs::render
