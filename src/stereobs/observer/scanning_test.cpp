#include "stereobs/observer/scanning.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "stereobs/core/test_support.h"
#include "stereobs/stats/lroc.h"

namespace stereobs::observer {
namespace {

using stereobs::testing::ErrorOf;

TEST(LocationMoments, groups_merged_in_order_are_the_moments_of_all_images) {
  std::mt19937_64 engine(1);
  std::normal_distribution<double> z;
  LocationMoments all(2, 3), folded(2, 3);
  for (int group = 0; group < 5; ++group) {
    LocationMoments part(2, 3);
    for (int i = 0; i < 16 + group; ++i)
      for (size_t o = 0; o < 2; ++o) {
        const std::vector<double> t = {100 + z(engine), 3 * z(engine), -7 + 0.1 * z(engine)};
        part.Add(o, t);
        all.Add(o, t);
      }
    folded.Merge(part);
  }
  for (size_t o = 0; o < 2; ++o) {
    EXPECT_EQ(folded.count(o), all.count(o));
    for (size_t g = 0; g < 3; ++g) {
      EXPECT_NEAR(folded.Mean(o, g), all.Mean(o, g), 1e-12 * (1 + std::fabs(all.Mean(o, g))));
      EXPECT_NEAR(folded.StdDev(o, g), all.StdDev(o, g), 1e-12 * all.StdDev(o, g));
    }
  }
  ByteWriter w;
  folded.Write(w);
  LocationMoments back(2, 3);
  ByteReader r(w.bytes(), "moments");
  back.Read(r);
  EXPECT_EQ(back.Mean(1, 2), folded.Mean(1, 2));
  EXPECT_EQ(back.StdDev(0, 1), folded.StdDev(0, 1));
  LocationMoments other(2, 4);
  ByteReader again(w.bytes(), "moments");
  EXPECT_NE(ErrorOf([&] { other.Read(again); }).find("not 2 at 4"), std::string::npos);
  LocationMoments flat(1, 2);
  flat.Add(0, {1.0, 2.0});
  flat.Add(0, {1.0, 3.0});
  EXPECT_NE(ErrorOf([&] { flat.StdDev(0, 0); }).find("does not vary"), std::string::npos);
}

// Nine locations whose statistics differ in offset and spread, as a scanned image's do: the
// normalized maximum finds the lesion as a scan with the exact normalization does, and far
// better than the raw maximum, which the widest location takes.
TEST(Scan, normalizing_each_location_recovers_the_exact_scan_and_beats_the_raw_maximum) {
  const size_t g = 9;
  const double d = 2.5;
  std::vector<double> offset(g), spread(g);
  for (size_t k = 0; k < g; ++k) {
    offset[k] = 10.0 * static_cast<double>(k);
    spread[k] = 0.5 + 0.5 * static_cast<double>(k);
  }
  std::mt19937_64 engine(3);
  std::normal_distribution<double> z;
  auto image = [&](int lesion) {
    std::vector<double> t(g);
    for (size_t k = 0; k < g; ++k)
      t[k] = offset[k] + spread[k] * (z(engine) + (static_cast<int>(k) == lesion ? d : 0));
    return t;
  };
  LocationMoments normal(1, g), exact(1, g);
  for (int i = 0; i < 4000; ++i) normal.Add(0, image(-1));
  // The exact normalization as moments: two images at offset +/- spread / sqrt 2 have mean
  // `offset` and sample standard deviation `spread`.
  for (int sign : {-1, 1}) {
    std::vector<double> t(g);
    for (size_t k = 0; k < g; ++k) t[k] = offset[k] + sign * spread[k] / std::sqrt(2.0);
    exact.Add(0, t);
  }
  stats::SearchScores estimated, known, raw;
  std::uniform_int_distribution<int> where(0, static_cast<int>(g) - 1);
  for (int i = 0; i < 600; ++i) {
    const std::vector<double> t = image(-1);
    estimated.absent.push_back(Scan(t, normal, 0).rating);
    known.absent.push_back(Scan(t, exact, 0).rating);
    raw.absent.push_back(*std::max_element(t.begin(), t.end()));
  }
  for (int i = 0; i < 600; ++i) {
    const int lesion = where(engine);
    const std::vector<double> t = image(lesion);
    const ScanResult e = Scan(t, normal, 0), k = Scan(t, exact, 0);
    estimated.present.push_back(e.rating);
    estimated.localized.push_back(static_cast<int>(e.mark) == lesion);
    known.present.push_back(k.rating);
    known.localized.push_back(static_cast<int>(k.mark) == lesion);
    const size_t m = static_cast<size_t>(std::max_element(t.begin(), t.end()) - t.begin());
    raw.present.push_back(t[m]);
    raw.localized.push_back(static_cast<int>(m) == lesion);
  }
  const stats::Difference vs_exact = stats::LrocAreaDifference(estimated, known, true, 0.95);
  EXPECT_LT(std::fabs(vs_exact.estimate), 0.01);
  EXPECT_LT(vs_exact.ci_low, 0.0);
  EXPECT_GT(vs_exact.ci_high, 0.0);
  const stats::Difference vs_raw = stats::LrocAreaDifference(estimated, raw, true, 0.95);
  EXPECT_GT(vs_raw.ci_low, 0.2) << "the raw maximum localizes the lesion at the widest location";
}

}  // namespace
}  // namespace stereobs::observer
