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
  const ObserverSet set(specs, LaguerreGaussChannels(4, 3, 2), settings, 1);
  EXPECT_EQ(set.Dimension(0), 32);  // hotelling:stereo
  EXPECT_EQ(set.Dimension(1), 16);  // hotelling:left
  EXPECT_EQ(set.Dimension(3), 27);  // hotelling:volume
  EXPECT_EQ(set.Dimension(4), 6);   // cho:stereo
  ObserverInputs in{Eigen::VectorXd::LinSpaced(16, 0, 15), Eigen::VectorXd::Constant(16, 2.0),
                    Eigen::VectorXd::Zero(27)};
  const Eigen::VectorXd stereo = set.Features(0, in);
  EXPECT_EQ(stereo[3], 3.0);
  EXPECT_EQ(stereo[16], 2.0);
  EXPECT_THROW(ParseObserver("cho:volume"), Error);
  EXPECT_THROW(ParseObserver("ideal:stereo"), Error);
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
