#include "stereobs/object/search_region.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>

#include "stereobs/core/error.h"
#include "stereobs/object/object_config.h"

namespace stereobs::object {
namespace {

TEST(SearchLocation, draws_are_uniform_in_the_region_and_each_image_s_own) {
  const SearchRegion r{4.0, {-6.0, 2.0}};
  const std::array<double, 3> nominal{15.5, 15.5, 11.5};
  const int n = 20000;
  std::array<double, 3> mean{}, m2{};
  for (uint32_t i = 0; i < n; ++i) {
    const std::array<double, 3> c = SearchLocation(7, i, nominal, r);
    ASSERT_LE(std::fabs(c[0] - nominal[0]), 4.0);
    ASSERT_LE(std::fabs(c[1] - nominal[1]), 4.0);
    ASSERT_GE(c[2] - nominal[2], -6.0);
    ASSERT_LE(c[2] - nominal[2], 2.0);
    for (int a = 0; a < 3; ++a) {
      mean[a] += c[a] / n;
      m2[a] += c[a] * c[a] / n;
    }
  }
  // Uniform on [a, b]: mean (a + b) / 2, variance (b - a)^2 / 12; within 4 standard errors.
  const std::array<double, 3> centre{15.5, 15.5, 11.5 - 2.0}, width{8.0, 8.0, 8.0};
  for (int a = 0; a < 3; ++a) {
    const double var = width[a] * width[a] / 12;
    EXPECT_NEAR(mean[a], centre[a], 4 * std::sqrt(var / n)) << a;
    EXPECT_NEAR(m2[a] - mean[a] * mean[a], var, 4 * var * std::sqrt(0.8 / n)) << a;
  }
  // Reproducible, and a function of the seed and the image alone.
  EXPECT_EQ(SearchLocation(7, 3, nominal, r), SearchLocation(7, 3, nominal, r));
  EXPECT_NE(SearchLocation(7, 3, nominal, r), SearchLocation(8, 3, nominal, r));
  EXPECT_NE(SearchLocation(7, 3, nominal, r), SearchLocation(7, 4, nominal, r));
}

TEST(CandidateGrid, covers_the_region_at_its_steps) {
  const std::array<double, 3> nominal{15.5, 15.5, 11.5};
  // The default search: 9 x 9 laterally at 5 depths.
  const auto grid = CandidateGrid(nominal, {4.0, {-6.0, 6.0}}, 1.0, 3.0);
  ASSERT_EQ(grid.size(), 9u * 9u * 5u);
  EXPECT_EQ(grid.front(), (std::array<double, 3>{11.5, 11.5, 5.5}));
  EXPECT_EQ(grid.back(), (std::array<double, 3>{19.5, 19.5, 17.5}));
  std::set<std::array<double, 3>> unique(grid.begin(), grid.end());
  EXPECT_EQ(unique.size(), grid.size());
  // No extent: the nominal centre alone (the detection task's one location).
  const auto one = CandidateGrid(nominal, {}, 1.0, 1.0);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0], nominal);
  // A step that does not divide the extent stops inside it.
  EXPECT_EQ(CandidateGrid(nominal, {2.5, {0, 0}}, 1.0, 1.0).size(), 25u);
}

TEST(SearchSignal, each_present_image_s_lesion_sits_at_its_drawn_location) {
  Schema schema;
  AddObjectKeys(schema);
  Config config(schema);
  config.Set("volume.size=32");
  config.Set("signal.depth=12");
  const Extent3 e{32, 32, 32};
  const SearchRegion r{4.0, {-6.0, 6.0}};
  for (uint32_t i : {0u, 1u, 99u}) {
    const std::array<double, 3> at = SearchLocation(5, i, {0.0, 0.0, 12.0}, r);
    const auto s = SearchSignal(config, e, r, 5, i);
    // Voxel coordinates: x and y from the volume's axis (voxel centres at integers, the axis at
    // 15.5), z from the front face (voxel 0 spans depth [0, 1)).
    EXPECT_NEAR(s->Centre()[0], 15.5 + at[0], 1e-12);
    EXPECT_NEAR(s->Centre()[2], at[2] - 0.5, 1e-12);
    EXPECT_GT(s->ValueAt(static_cast<int64_t>(std::lround(s->Centre()[0])),
                         static_cast<int64_t>(std::lround(s->Centre()[1])),
                         static_cast<int64_t>(std::lround(s->Centre()[2]))),
              0);
  }
  CheckSearchRegion(config, e, r);
  const std::string error = [&] {
    try {
      CheckSearchRegion(config, e, {4.0, {-6.0, 30.0}});
    } catch (const Error& x) {
      return std::string(x.what());
    }
    return std::string();
  }();
  EXPECT_NE(error.find("search region reaches outside the volume"), std::string::npos) << error;
}

}  // namespace
}  // namespace stereobs::object
