#include "stereobs/observer/training.h"

#include <gtest/gtest.h>

#include "stereobs/core/random.h"
#include "stereobs/core/test_support.h"
#include "stereobs/observer/channels.h"
#include "stereobs/observer/observer_config.h"

namespace stereobs::observer {
namespace {

using stereobs::testing::ErrorOf;

ObserverSet Set(const std::vector<std::string>& names, ObserverSettings settings = {}) {
  settings.roi_size = 3;
  settings.volume_roi_size = 2;
  std::vector<ObserverSpec> specs;
  for (const std::string& n : names) specs.push_back(ParseObserver(n));
  return ObserverSet(specs, LaguerreGaussChannels(3, 2, 1.5), settings, 7);
}

// Inputs with a known signal: each pixel N(0, 1) from the image's own stream, plus 0.8 in the
// centre pixel of both eyes under H1.
ObserverInputs Image(const object::ImageKey& key) {
  const RandomStream s{3, Stream::kBackgroundVoxels, static_cast<uint32_t>(key.hypothesis),
                       key.index};
  ObserverInputs in{Eigen::VectorXd(9), Eigen::VectorXd(9), Eigen::VectorXd(8)};
  for (int i = 0; i < 9; ++i) {
    in.left[i] = s.NormalAt(static_cast<uint64_t>(i));
    in.right[i] = s.NormalAt(static_cast<uint64_t>(9 + i));
  }
  for (int i = 0; i < 8; ++i) in.volume[i] = s.NormalAt(static_cast<uint64_t>(18 + i));
  if (key.hypothesis == object::Hypothesis::kPresent) in.left[4] += 0.8, in.right[4] += 0.8;
  return in;
}

TEST(Training, the_split_follows_the_fraction_and_resubstitution) {
  ObserverSettings s;
  s.train_fraction = 0.3;
  ImageSplit split = Set({"hotelling:left"}, s).Split(100);
  EXPECT_EQ(split.train, 30);
  EXPECT_EQ(split.first_test, 30);
  EXPECT_EQ(split.test, 70);
  s.resubstitution = true;
  split = Set({"hotelling:left"}, s).Split(100);
  EXPECT_EQ(split.train, 100);
  EXPECT_EQ(split.first_test, 0);
  EXPECT_EQ(split.test, 100);
  std::string m = ErrorOf([] { Set({"hotelling:left"}).Split(3); });
  EXPECT_NE(m.find("fewer than 2"), std::string::npos) << m;
  m = ErrorOf([] { Set({"hotelling:stereo"}).Split(20); });
  EXPECT_NE(m.find("observer 'hotelling:stereo' has 18 dimensions"), std::string::npos) << m;
}

TEST(Training, grouped_moments_are_the_same_bits_however_the_groups_are_run) {
  const ObserverSet set = Set({"hotelling:stereo", "cho:left", "hotelling:volume"});
  const int64_t train = 75;  // four full groups and a partial one
  const TrainingMoments one = AccumulateTraining(set, train, Image);
  // The groups accumulated in another order, then merged in index order, as threads do.
  std::vector<TrainingMoments> groups;
  for (int64_t g = 0; g * kTrainingGroup < train; ++g) groups.emplace_back(set);
  for (int64_t g = static_cast<int64_t>(groups.size()) - 1; g >= 0; --g)
    for (int64_t i = g * kTrainingGroup; i < std::min(train, (g + 1) * kTrainingGroup); ++i)
      for (object::Hypothesis h : {object::Hypothesis::kAbsent, object::Hypothesis::kPresent})
        groups[static_cast<size_t>(g)].Add(h, Image({h, static_cast<uint32_t>(i)}));
  TrainingMoments merged(set);
  for (const TrainingMoments& g : groups) merged.Merge(g);
  for (size_t o = 0; o < set.size(); ++o)
    for (object::Hypothesis h : {object::Hypothesis::kAbsent, object::Hypothesis::kPresent}) {
      EXPECT_EQ(one.Of(o, h).count(), train);
      EXPECT_EQ(one.Of(o, h).mean(), merged.Of(o, h).mean());
      EXPECT_EQ(one.Of(o, h).scatter(), merged.Of(o, h).scatter());
    }
  // GroupedMoments on the rows of the same features agrees bit for bit.
  Eigen::MatrixXd rows(train, 18);
  for (int64_t i = 0; i < train; ++i)
    rows.row(i) = set.Features(0, Image({object::Hypothesis::kPresent, static_cast<uint32_t>(i)}))
                      .transpose();
  const stats::ClassMoments grouped = GroupedMoments(rows);
  EXPECT_EQ(grouped.mean(), one.Of(0, object::Hypothesis::kPresent).mean());
  EXPECT_EQ(grouped.scatter(), one.Of(0, object::Hypothesis::kPresent).scatter());
}

TEST(Training, statistics_are_the_template_on_the_features_plus_reproducible_internal_noise) {
  ObserverSettings s;
  s.internal_noise = 0.5;
  const ObserverSet set = Set({"hotelling:stereo", "cho:stereo"}, s);
  const TrainingMoments moments = AccumulateTraining(set, 200, Image);
  const TrainedObservers trained(set, moments);
  const object::ImageKey key{object::Hypothesis::kPresent, 250};
  const ObserverInputs in = Image(key);
  // Hotelling: no internal noise, exactly w^T x.
  EXPECT_EQ(trained.Statistic(0, in, key), trained.Template(0).w.dot(set.Features(0, in)));
  // CHO: internal noise from the image's own stream, the same on every call.
  const double a = trained.Statistic(1, in, key), b = trained.Statistic(1, in, key);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, trained.Template(1).w.dot(set.Features(1, in)));
  EXPECT_NE(a, trained.Statistic(1, in, {object::Hypothesis::kPresent, 251}));
  EXPECT_EQ(trained.Score(in, key), (std::vector<double>{trained.Statistic(0, in, key), a}));
}

TEST(Training, results_detect_the_known_signal_with_intervals) {
  const ObserverSet set = Set({"hotelling:stereo", "hotelling:left"});
  const ImageSplit split = set.Split(1200);
  const TrainedObservers trained(set, AccumulateTraining(set, split.train, Image));
  Statistics statistics(set.size());
  for (int64_t t = 0; t < split.test; ++t)
    for (object::Hypothesis h : {object::Hypothesis::kAbsent, object::Hypothesis::kPresent}) {
      const object::ImageKey key{h, static_cast<uint32_t>(split.first_test + t)};
      for (size_t o = 0; o < set.size(); ++o)
        statistics[o][static_cast<size_t>(h)].push_back(trained.Statistic(o, Image(key), key));
    }
  const std::vector<ObserverResult> r = trained.Results(statistics);
  ASSERT_EQ(r.size(), 2u);
  // SNR of a mean shift 0.8 in one pixel of white unit noise: 0.8 per eye, 0.8 sqrt 2 for both.
  EXPECT_NEAR(r[0].snr.snr_corrected, 0.8 * std::sqrt(2.0), 0.12);
  EXPECT_NEAR(r[1].snr.snr_corrected, 0.8, 0.1);
  EXPECT_LT(r[0].snr.ci_low, r[0].snr.snr_corrected);
  EXPECT_GT(r[0].auc.auc, r[1].auc.auc);
  EXPECT_EQ(r[0].train, (std::array<int64_t, 2>{600, 600}));
  EXPECT_EQ(r[0].test, (std::array<int64_t, 2>{600, 600}));
  EXPECT_EQ(r[0].statistics[1], statistics[0][1]);
}

// White unit noise on 8 x 8 ROIs with a Gaussian blob under H1, for the closed forms.
constexpr int kWhiteRoi = 8;
Eigen::VectorXd Blob() {
  Eigen::VectorXd s(kWhiteRoi * kWhiteRoi);
  for (int y = 0; y < kWhiteRoi; ++y)
    for (int x = 0; x < kWhiteRoi; ++x)
      s[y * kWhiteRoi + x] = 0.5 * std::exp(-(std::pow(x - 3.5, 2) + std::pow(y - 3.5, 2)) / 4);
  return s;
}
ObserverInputs WhiteImage(const object::ImageKey& key) {
  const RandomStream s{5, Stream::kBackgroundVoxels, static_cast<uint32_t>(key.hypothesis),
                       key.index};
  const int64_t p = kWhiteRoi * kWhiteRoi;
  ObserverInputs in{Eigen::VectorXd(p), Eigen::VectorXd(p), Eigen::VectorXd()};
  for (int64_t i = 0; i < p; ++i) {
    in.left[i] = s.NormalAt(static_cast<uint64_t>(i));
    in.right[i] = s.NormalAt(static_cast<uint64_t>(p + i));
  }
  if (key.hypothesis == object::Hypothesis::kPresent) in.left += Blob(), in.right += Blob();
  return in;
}

std::vector<ObserverResult> TrainAndTest(const ObserverSet& set, int64_t images,
                                         ObserverInputs (*image)(const object::ImageKey&)) {
  const ImageSplit split = set.Split(images);
  const TrainedObservers trained(set, AccumulateTraining(set, split.train, image));
  Statistics statistics(set.size());
  for (int64_t t = 0; t < split.test; ++t)
    for (object::Hypothesis h : {object::Hypothesis::kAbsent, object::Hypothesis::kPresent}) {
      const object::ImageKey key{h, static_cast<uint32_t>(split.first_test + t)};
      const std::vector<double> scores = trained.Score(image(key), key);
      for (size_t o = 0; o < set.size(); ++o)
        statistics[o][static_cast<size_t>(h)].push_back(scores[o]);
    }
  return trained.Results(statistics);
}

TEST(Training, npw_and_npwe_snr_on_white_noise_equal_their_closed_forms) {
  ObserverSettings settings;
  settings.roi_size = kWhiteRoi;
  const double ppd = 20;
  const EyeFilterParams eye;
  FeatureMaps maps;
  maps.eye_filter = EyeFilterMatrix(kWhiteRoi, ppd, eye);
  std::vector<ObserverSpec> specs;
  for (const char* n : {"hotelling:left", "npw:left", "npwe:left", "npwe:stereo"})
    specs.push_back(ParseObserver(n));
  const ObserverSet set(specs, maps, settings, 3);
  const std::vector<ObserverResult> r = TrainAndTest(set, 6000, WhiteImage);

  // NPW on white noise of variance 1 is the ideal observer: SNR = |s|.
  const Eigen::VectorXd s = Blob();
  const double npw = s.norm();
  // NPWE: t = (E s)^T (E g), SNR^2 = (sum_k E^2 |S|^2)^2 / (N^2 sum_k E^4 |S|^2), S the DFT of s.
  double e2 = 0, e4 = 0;
  const int n = kWhiteRoi;
  for (int ky = 0; ky < n; ++ky)
    for (int kx = 0; kx < n; ++kx) {
      double re = 0, im = 0;
      for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
          const double phase = -2 * M_PI * static_cast<double>(kx * x + ky * y) / n;
          re += s[y * n + x] * std::cos(phase);
          im += s[y * n + x] * std::sin(phase);
        }
      auto signed_cycles = [&](int k) { return static_cast<double>(k < n / 2 ? k : k - n); };
      const double f = std::hypot(signed_cycles(kx), signed_cycles(ky)) / n * ppd;
      const double e = EyeFilterResponse(f, eye), power = re * re + im * im;
      e2 += e * e * power;
      e4 += e * e * e * e * power;
    }
  const double npwe = e2 / std::sqrt(n * n * e4);
  ASSERT_LT(npwe, 0.95 * npw);  // the eye filter loses information: the test can tell them apart

  for (const auto& [o, truth] :
       {std::pair{1, npw}, std::pair{2, npwe}, std::pair{3, npwe * std::sqrt(2.0)}}) {
    const ObserverResult& x = r[static_cast<size_t>(o)];
    EXPECT_EQ(x.snr_correction, SnrCorrection::kHeldOut);
    EXPECT_NEAR(x.snr.snr_corrected, truth, 4 * x.held_out.standard_error) << x.spec.name;
    // The trained template's own SNR under the true statistics, noise-free in the test images.
    const Eigen::VectorXd w = x.template_w.head(n * n);
    EXPECT_NEAR(w.dot(s) / w.norm(), o == 1 ? npw : npwe, 0.02 * truth) << x.spec.name;
    EXPECT_NEAR(x.snr.snr, truth, 0.05 * truth) << x.spec.name;  // the plug-in
  }
  // NPW equals the Hotelling observer here; efficiencies follow. Held-out SNRs on both sides:
  // NPW and NPWE have no corrected ideal SNR, so no ideal efficiency.
  EXPECT_EQ(*r[0].efficiency_ideal, 1.0);
  EXPECT_EQ(*r[0].efficiency_held_out, 1.0);
  for (size_t o : {1, 2}) {
    EXPECT_FALSE(r[o].efficiency_ideal.has_value());
    EXPECT_EQ(*r[o].efficiency_held_out,
              std::pow(r[o].held_out.estimate / r[0].held_out.estimate, 2));
  }
  EXPECT_NEAR(*r[1].efficiency_held_out, 1.0, 0.1);
  EXPECT_NEAR(*r[2].efficiency_held_out, std::pow(npwe / npw, 2), 0.1);
  EXPECT_FALSE(r[3].efficiency_held_out.has_value());  // no hotelling:stereo in the list
}

TEST(ObserverConfig, reads_its_own_table_only) {
  const Schema& schema = stereobs::testing::StageSchema<AddObserverKeys>();
  const Config c = stereobs::testing::ConfigOf(
      schema, {"observer.list=[\"cho:left\"]", "observer.roi_size=8", "observer.confidence=0.9",
               "observer.internal_noise=0.25", "observer.resubstitution=true"});
  const ObserverSet set = CreateObserverSet(c, 11);
  EXPECT_EQ(set.seed(), 11u);
  EXPECT_EQ(set.settings().roi_size, 8);
  EXPECT_EQ(set.settings().confidence, 0.9);
  EXPECT_EQ(set.settings().internal_noise, 0.25);
  EXPECT_TRUE(set.settings().resubstitution);
  EXPECT_EQ(set.channels().rows(), 64);
}

}  // namespace
}  // namespace stereobs::observer
