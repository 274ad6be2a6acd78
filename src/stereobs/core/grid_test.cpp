#include "stereobs/core/grid.h"

#include <gtest/gtest.h>

#include "stereobs/core/image.h"

namespace stereobs {
namespace {

TEST(Grid, voxel_and_world_coordinates_follow_one_rule) {
  const Extent3 e{4, 6, 8};
  // Voxel centres sit half a voxel in from the faces: voxel 0 at -n/2 + 1/2.
  EXPECT_EQ(VoxelToWorld(0.0, 4), -1.5);
  EXPECT_EQ(VoxelToWorld(3.0, 4), 1.5);
  EXPECT_EQ(WorldToVoxel(-4.0, 8), -0.5);  // the front face z = -nz/2
  const Vec3 w = VoxelToWorld({1.25, 2.5, 7.0}, e);
  EXPECT_EQ(w, (Vec3{-0.25, 0.0, 3.5}));
  const auto v = WorldToVoxel(w, e);
  EXPECT_EQ(v[0], 1.25);
  EXPECT_EQ(v[1], 2.5);
  EXPECT_EQ(v[2], 7.0);
}

TEST(Grid, a_region_knows_where_it_sits_in_the_whole_volume) {
  Grid3<uint8_t> whole(Extent3{8, 8, 8});
  EXPECT_FALSE(whole.IsRegion());
  EXPECT_EQ(whole.whole_extent(), whole.extent());
  Grid3<uint8_t> part(Extent3{2, 3, 4});
  part.PlaceIn({1, 2, 3}, whole.extent());
  EXPECT_TRUE(part.IsRegion());
  EXPECT_EQ(part.origin(), (std::array<int64_t, 3>{1, 2, 3}));
  EXPECT_EQ(part.whole_extent(), (Extent3{8, 8, 8}));
  EXPECT_THROW(part.PlaceIn({7, 0, 0}, whole.extent()), InternalError);  // would stick out
}

TEST(Image, a_window_knows_where_it_sits_in_its_frame) {
  Image<float> frame(10, 6);
  EXPECT_EQ(frame.x0(), 0);
  EXPECT_EQ(frame.frame_width(), 10);
  EXPECT_EQ(frame.frame_height(), 6);
  Image<float> window(4, 2);
  window.PlaceIn(5, 3, 10, 6);
  EXPECT_EQ(window.x0(), 5);
  EXPECT_EQ(window.y0(), 3);
  EXPECT_EQ(window.frame_width(), 10);
  EXPECT_THROW(window.PlaceIn(7, 0, 10, 6), InternalError);
}

}  // namespace
}  // namespace stereobs
