#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "stereobs/core/random.h"
#include "stereobs/core/test_support.h"
#include "stereobs/observer/channels.h"
#include "stereobs/observer/hotelling.h"
#include "stereobs/observer/observer_set.h"
#include "stereobs/observer/roi.h"

namespace stereobs::observer {
namespace {

using stereobs::testing::ErrorOf;

TEST(Channels, laguerre_gauss_channels_are_orthonormal) {
  // The continuous functions are orthonormal in the plane; on a pixel grid much wider than a
  // the sums are too, to about 1e-3.
  const Eigen::MatrixXd u = LaguerreGaussChannels(96, 5, 10);
  const Eigen::MatrixXd gram = u.transpose() * u;
  EXPECT_LT((gram - Eigen::MatrixXd::Identity(5, 5)).cwiseAbs().maxCoeff(), 1e-3);
}

TEST(Channels, laguerre_gauss_first_channel_is_the_gaussian) {
  const Eigen::MatrixXd u = LaguerreGaussChannels(9, 3, 4);
  // Pixel (4, 4) is the centre of a 9 x 9 ROI: u_0 = sqrt(2) / a there.
  EXPECT_NEAR(u(4 * 9 + 4, 0), std::sqrt(2.0) / 4, 1e-15);
  // At r^2 = 1 the second channel is (sqrt 2 / a) exp(-pi / a^2) (1 - 2 pi / a^2).
  const double a2 = 16;
  EXPECT_NEAR(u(4 * 9 + 5, 1), std::sqrt(2.0) / 4 * std::exp(-M_PI / a2) * (1 - 2 * M_PI / a2),
              1e-15);
}

TEST(Channels, gabor_and_dog_channels_have_their_shapes) {
  const Eigen::MatrixXd g = GaborChannels(16, {1.0 / 8}, {0.0, M_PI / 2}, 0.56);
  EXPECT_EQ(g.cols(), 4);  // one frequency, two orientations, two phases
  const Eigen::MatrixXd d = DogChannels(16, 3, 1.0, 2.0, 1.67);
  EXPECT_EQ(d.cols(), 3);
  // A DOG channel is positive at the centre's ring between its two scales and sums to
  // (Q^2 - 1) 2 pi s^2 over the plane.
  EXPECT_NEAR(d.col(0).sum(), (1.67 * 1.67 - 1) * 2 * M_PI * 1.0, 0.05);
}

stats::ClassMoments Sample(Eigen::Index p, int n, double shift, uint32_t seed,
                           bool constant_input) {
  CounterRng rng(RandomStream{seed, Stream::kImagingNoise, 0, 0});
  stats::ClassMoments m(p);
  for (int i = 0; i < n; ++i) {
    Eigen::VectorXd x(p);
    for (Eigen::Index j = 0; j < p; ++j) x[j] = rng.Normal() + shift;
    if (constant_input) x[0] = 7;
    m.Add(x);
  }
  return m;
}

TEST(Hotelling, too_few_images_say_how_many_are_needed) {
  const std::string m = ErrorOf([] {
    TrainHotelling(Sample(50, 30, 0, 1, false), Sample(50, 30, 1, 2, false), "hotelling:left");
  });
  EXPECT_NE(m.find("observer 'hotelling:left': 50 dimensions need at least 108 training images (54 "
                   "per class), it has 60"),
            std::string::npos)
      << m;
}

TEST(Hotelling, zero_variance_input_is_a_singular_covariance) {
  const std::string m =
      ErrorOf([] { TrainHotelling(Sample(5, 100, 0, 1, true), Sample(5, 100, 1, 2, true), "x"); });
  EXPECT_NE(m.find("singular"), std::string::npos) << m;
}

TEST(Hotelling, nan_inputs_are_refused) {
  stats::ClassMoments a = Sample(3, 50, 0, 1, false), b = Sample(3, 50, 1, 2, false);
  Eigen::VectorXd bad = Eigen::VectorXd::Zero(3);
  bad[1] = std::numeric_limits<double>::quiet_NaN();
  a.Add(bad);
  EXPECT_NE(ErrorOf([&] { TrainHotelling(a, b, "x"); }).find("NaN"), std::string::npos);
}

TEST(Hotelling, template_is_the_inverse_covariance_times_the_mean_difference) {
  const stats::ClassMoments a = Sample(4, 400, 0, 3, false), b = Sample(4, 400, 0.5, 4, false);
  const HotellingTemplate t = TrainHotelling(a, b, "x");
  const Eigen::MatrixXd k = stats::PooledCovariance(a, b);
  EXPECT_LT((k * t.w - (b.mean() - a.mean())).norm(), 1e-10);
  EXPECT_NEAR(t.d2, t.w.dot(b.mean() - a.mean()), 1e-12);
  // Internal noise inflates the variances and lowers D^2.
  EXPECT_LT(TrainHotelling(a, b, "x", 0.5).d2, t.d2);
}

TEST(Roi, is_centred_on_the_projection_and_must_fit) {
  const Roi r = RoiAround(100.5, 50.5, 16, 256, 256, "left");
  EXPECT_EQ(r.x0, 93);  // pixel 100 is the ROI's column 7 or 8 of 16: centre 100.5 = 93 + 7.5
  EXPECT_EQ(r.y0, 43);
  const std::string m = ErrorOf([] { RoiAround(3.0, 50.0, 16, 256, 256, "right"); });
  EXPECT_NE(m.find("right eye"), std::string::npos) << m;
  EXPECT_NE(m.find("does not fit"), std::string::npos) << m;
}

TEST(ObserverSet, names_parse_and_dimensions_follow_the_view) {
  std::vector<ObserverSpec> specs;
  for (const std::string& n : ObserverNames()) specs.push_back(ParseObserver(n));
  ObserverSettings settings;
  settings.roi_size = 4;
  settings.volume_roi_size = 3;
  FeatureMaps maps;
  maps.channels = LaguerreGaussChannels(4, 3, 2);
  maps.binocular_left = Eigen::MatrixXd::Ones(16, 9);
  maps.binocular_right = Eigen::MatrixXd::Ones(16, 9);
  maps.volume_channels = LaguerreGaussChannels3d(3, 2, 2);
  maps.slice_channels = LaguerreGaussChannels(3, 2, 2);
  maps.eye_filter = EyeFilterMatrix(4, 10, {});
  const ObserverSet set(specs, maps, settings, 1);
  auto dimension = [&](const std::string& name) {
    for (size_t o = 0; o < set.size(); ++o)
      if (set.spec(o).name == name) return set.Dimension(o);
    ADD_FAILURE() << name;
    return Eigen::Index{-1};
  };
  EXPECT_EQ(dimension("hotelling:stereo"), 32);
  EXPECT_EQ(dimension("hotelling:left"), 16);
  EXPECT_EQ(dimension("hotelling:volume"), 27);
  EXPECT_EQ(dimension("cho:stereo"), 6);
  EXPECT_EQ(dimension("cho:volume"), 2);
  EXPECT_EQ(dimension("npw:volume"), 27);
  EXPECT_EQ(dimension("npwe:stereo"), 32);
  EXPECT_EQ(dimension("bcho:stereo"), 18);
  EXPECT_EQ(dimension("mscho_a:volume"), 6);  // 3 slices x 2 channels
  EXPECT_EQ(dimension("mscho_c:volume"), 6);
  ObserverInputs in{Eigen::VectorXd::LinSpaced(16, 0, 15), Eigen::VectorXd::Constant(16, 2.0),
                    Eigen::VectorXd::LinSpaced(27, 0, 26)};
  const Eigen::VectorXd stereo = set.Features(0, in);
  EXPECT_EQ(stereo[3], 3.0);
  EXPECT_EQ(stereo[16], 2.0);
  // The msCHO's features are each depth slice's channel outputs, slice by slice.
  for (size_t o = 0; o < set.size(); ++o)
    if (set.spec(o).name == "mscho_b:volume") {
      const Eigen::VectorXd f = set.Features(o, in);
      EXPECT_NEAR(f[2], maps.slice_channels.col(0).dot(in.volume.segment(9, 9)), 1e-12);
      EXPECT_NEAR(f[5], maps.slice_channels.col(1).dot(in.volume.segment(18, 9)), 1e-12);
      // A template on the features is one on the voxels with the same statistic.
      const Eigen::VectorXd w = Eigen::VectorXd::LinSpaced(6, 1, 6);
      EXPECT_NEAR(set.InputTemplate(o, w).dot(in.volume), w.dot(f), 1e-9);
    }
  EXPECT_THROW(ParseObserver("mscho_a:stereo"), Error);
  EXPECT_THROW(ParseObserver("npwe:volume"), Error);
  EXPECT_THROW(ParseObserver("ideal:stereo"), Error);
  EXPECT_NE(ErrorOf([] { ParseObserver("bcho:left"); }).find("bcho reads stereo"),
            std::string::npos);
}

TEST(Channels, laguerre_gauss_3d_channels_are_orthonormal) {
  const Eigen::MatrixXd u = LaguerreGaussChannels3d(40, 3, 6);
  const Eigen::MatrixXd gram = u.transpose() * u;
  EXPECT_LT((gram - Eigen::MatrixXd::Identity(3, 3)).cwiseAbs().maxCoeff(), 1e-3);
}

TEST(Channels, shifted_channels_are_the_same_profiles_moved) {
  const Eigen::MatrixXd centred = LaguerreGaussChannels(9, 3, 3),
                        shifted = LaguerreGaussChannels(9, 3, 3, 2.0);
  // Pixel (x, y) of the shifted set is pixel (x - 2, y) of the centred one.
  for (int64_t y = 0; y < 9; ++y)
    for (int64_t x = 2; x < 9; ++x)
      for (int64_t j = 0; j < 3; ++j)
        EXPECT_DOUBLE_EQ(shifted(y * 9 + x, j), centred(y * 9 + x - 2, j));
}

TEST(Channels, eye_filter_scales_each_frequency_by_its_response) {
  // A cosine of k cycles across the ROI is an eigenvector of the circular filter, with
  // eigenvalue E(|k| / N ppd).
  const int64_t n = 12;
  const double ppd = 30;
  const EyeFilterParams p;
  const Eigen::MatrixXd e = EyeFilterMatrix(n, ppd, p);
  EXPECT_LT((e - e.transpose()).cwiseAbs().maxCoeff(), 1e-12);
  for (auto [kx, ky] : {std::pair{1, 0}, std::pair{2, 3}, std::pair{0, 6}, std::pair{5, 5}}) {
    Eigen::VectorXd v(n * n);
    for (int64_t y = 0; y < n; ++y)
      for (int64_t x = 0; x < n; ++x)
        v[y * n + x] = std::cos(2 * M_PI * static_cast<double>(kx * x + ky * y) / n);
    const double f = std::hypot(kx, ky) / static_cast<double>(n) * ppd;
    EXPECT_LT((e * v - EyeFilterResponse(f, p) * v).cwiseAbs().maxCoeff(), 1e-9)
        << kx << ", " << ky;
  }
  // The constant has no response (f^n at f = 0), and the peak is at (n / (c g))^(1/g) cpd.
  EXPECT_LT((e * Eigen::VectorXd::Ones(n * n)).cwiseAbs().maxCoeff(), 1e-12);
  const double peak = std::sqrt(1.3 / (0.04 * 2));
  EXPECT_GT(EyeFilterResponse(peak, p), EyeFilterResponse(peak * 1.05, p));
  EXPECT_GT(EyeFilterResponse(peak, p), EyeFilterResponse(peak * 0.95, p));
}

TEST(Hotelling, two_stage_observers_are_at_most_the_hotelling_observer_on_their_features) {
  // Three slices of two channels; the multi-slice observers are Hotelling observers restricted
  // to a subspace of the features, so their plug-in D^2 cannot exceed the full one.
  const stats::ClassMoments a = Sample(6, 300, 0, 11, false), b = Sample(6, 300, 0.2, 12, false);
  const double full = TrainHotelling(a, b, "c").d2;
  const HotellingTemplate each = TrainTwoStage(a, b, "a", 3, false),
                          shared = TrainTwoStage(a, b, "b", 3, true);
  EXPECT_LE(each.d2, full + 1e-12);
  EXPECT_LE(shared.d2, full + 1e-12);
  // Independent slices: slice templates lose nothing, so a's D^2 is close to the full one.
  EXPECT_GT(each.d2, 0.9 * full);
  // One slice: the two-stage observer is the Hotelling observer.
  EXPECT_NEAR(TrainTwoStage(a, b, "a", 1, false).d2, full, 1e-9 * full);
  // The template gives the same D^2 on the features.
  EXPECT_NEAR(each.w.dot(b.mean() - a.mean()), each.d2, 1e-9 * each.d2);
}

TEST(Hotelling, the_matched_filter_snr_is_its_signal_over_its_spread) {
  const stats::ClassMoments a = Sample(4, 400, 0, 3, false), b = Sample(4, 400, 0.5, 4, false);
  const HotellingTemplate t =
      TrainMatched(a, b, "npw", [](const Eigen::VectorXd& ds) { return ds; });
  const Eigen::VectorXd ds = b.mean() - a.mean();
  const Eigen::MatrixXd k = stats::PooledCovariance(a, b);
  EXPECT_EQ(t.w, ds);
  EXPECT_NEAR(t.d2, std::pow(ds.squaredNorm(), 2) / ds.dot(k * ds), 1e-12);
  // No prewhitening: never above the Hotelling observer's.
  EXPECT_LE(t.d2, TrainHotelling(a, b, "x").d2);
  EXPECT_LT(TrainMatched(
                a, b, "npwe", [](const Eigen::VectorXd& v) { return v; }, 0.5)
                .d2,
            t.d2);
}

}  // namespace
}  // namespace stereobs::observer

namespace stereobs::observer {
namespace {

TEST(Roi, eye_regions_sit_on_the_projection_and_one_window_holds_both) {
  render::RigParams p;
  p.width = 128;
  p.height = 96;
  p.eye_separation = 40;
  const render::StereoRig rig(p);
  const Vec3 world{3.0, -2.0, -20.0};  // in front of the plane of zero parallax
  const EyeRegions r = PlaceEyeRegions(8, rig, world);
  for (int eye = 0; eye < 2; ++eye) {
    const auto at =
        rig.OffAxisEye(eye == 0 ? render::Eye::kLeft : render::Eye::kRight).Project(world);
    EXPECT_EQ(r.signal_x[eye], at[0]);
    EXPECT_EQ(r.roi[eye], RoiAround(at[0], at[1], 8, 128, 96, "eye"));
    // Inside the window, with a row to spare above and below.
    EXPECT_GE(r.roi[eye].x0, r.window.x0);
    EXPECT_LE(r.roi[eye].x0 + 8, r.window.x0 + r.window.width);
    EXPECT_GE(r.roi[eye].y0 - 1, r.window.y0);
    EXPECT_LE(r.roi[eye].y0 + 9, r.window.y0 + r.window.height);
  }
  EXPECT_NE(r.signal_x[0], r.signal_x[1]);  // disparity
  const std::string m = ErrorOf([&] { PlaceEyeRegions(120, rig, world); });
  EXPECT_NE(m.find("does not fit"), std::string::npos) << m;
}

}  // namespace
}  // namespace stereobs::observer
