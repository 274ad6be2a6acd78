#include "stereobs/stats/estimation.h"

#include <gtest/gtest.h>

#include <cmath>

#include "stereobs/core/random.h"
#include "stereobs/stats/moments.h"

namespace stereobs::stats {
namespace {

// n draws of N(0, I_p) as the rows' sample covariance (nu = n - 1).
Eigen::MatrixXd SampleCovariance(int64_t p, int64_t n, CounterRng& rng) {
  ClassMoments m(p);
  for (int64_t i = 0; i < n; ++i) {
    Eigen::VectorXd x(p);
    for (Eigen::Index j = 0; j < p; ++j) x[j] = rng.Normal();
    m.Add(x);
  }
  return m.Covariance();
}

Eigen::VectorXd Signal(int64_t p, double scale, double phase) {
  Eigen::VectorXd d(p);
  for (Eigen::Index j = 0; j < p; ++j)
    d[j] = scale * std::cos(0.7 * static_cast<double>(j) + phase);
  return d;
}

TEST(Estimation, the_bound_from_sample_covariances_is_unbiased_and_its_interval_covers) {
  // White unit noise, exact derivatives: J = D^T D, the depth-alone bound 1 / J_00 and the
  // marginal [J^-1]_00 of two correlated parameters.
  const int64_t p = 10, n = 60, trials = 600;
  Eigen::MatrixXd d(p, 2);
  d.col(0) = Signal(p, 0.6, 0);
  d.col(1) = Signal(p, 0.5, 0.9);
  const Eigen::MatrixXd j = d.transpose() * d;
  const double alone = 1 / j(0, 0), marginal = j.inverse()(0, 0);
  ASSERT_GT(marginal, 1.2 * alone);  // the nuisance parameter costs: the test can tell
  CounterRng rng(RandomStream{21, Stream::kImagingNoise, 0, 0});
  int covered_alone = 0, covered_marginal = 0;
  double sum_alone = 0, sum_marginal = 0, sum_j = 0, sum_plug_in = 0;
  for (int64_t t = 0; t < trials; ++t) {
    const FisherInformation f = FisherFromImages(d, {}, 0, SampleCovariance(p, n, rng), n - 1);
    const CramerRaoBound a = f.Alone(0), m = f.Marginal(0);
    ASSERT_TRUE(a.bounded && m.bounded);
    EXPECT_LT(a.std_dev, m.std_dev);
    covered_alone += a.ci_low <= std::sqrt(alone) && std::sqrt(alone) <= a.ci_high;
    covered_marginal += m.ci_low <= std::sqrt(marginal) && std::sqrt(marginal) <= m.ci_high;
    sum_alone += a.variance;
    sum_marginal += m.variance;
    sum_j += f.corrected()(0, 0);
    sum_plug_in += f.plug_in()(0, 0);
  }
  const double tr = static_cast<double>(trials);
  EXPECT_NEAR(covered_alone / tr, 0.95, 0.025);
  EXPECT_NEAR(covered_marginal / tr, 0.95, 0.025);
  // Unbiased to Monte Carlo error (the variance estimates have a relative spread of about
  // sqrt(2 / (nu - p)) = 0.2 per trial, 0.008 over the trials).
  EXPECT_NEAR(sum_alone / tr / alone, 1.0, 0.03);
  EXPECT_NEAR(sum_marginal / tr / marginal, 1.0, 0.03);
  EXPECT_NEAR(sum_j / tr / j(0, 0), 1.0, 0.03);
  EXPECT_GT(sum_plug_in / tr / j(0, 0), 1.15);  // the plug-in is biased, by nu / (nu - p - 1)
}

TEST(Estimation, noisy_derivatives_are_corrected_for_their_noise) {
  // Derivatives that differ from image to image (a nonlinear chain): d_i = d + tau e_i. The
  // plug-in gains tr(K^-1 Cov(D hat)) = p tau^2 / N; the corrected information does not.
  const int64_t p = 8, n = 400, pairs = 50, trials = 300;
  const double tau = 0.5;
  const Eigen::VectorXd d = Signal(p, 0.4, 0.3);
  CounterRng rng(RandomStream{22, Stream::kImagingNoise, 0, 0});
  double sum_corrected = 0, sum_plug_in = 0;
  for (int64_t t = 0; t < trials; ++t) {
    Eigen::MatrixXd rows(pairs, p);
    for (int64_t i = 0; i < pairs; ++i)
      for (Eigen::Index k = 0; k < p; ++k) rows(i, k) = d[k] + tau * rng.Normal();
    const Eigen::VectorXd mean = rows.colwise().mean().transpose();
    const Eigen::MatrixXd centred = rows.rowwise() - mean.transpose();
    const std::vector<std::vector<Eigen::MatrixXd>> scatter = {{centred.transpose() * centred}};
    const FisherInformation f =
        FisherFromImages(mean, scatter, pairs, SampleCovariance(p, n, rng), n - 1);
    sum_corrected += f.corrected()(0, 0);
    sum_plug_in += f.plug_in()(0, 0);
  }
  const double truth = d.squaredNorm(), tr = static_cast<double>(trials);
  EXPECT_NEAR(sum_corrected / tr / truth, 1.0, 0.04);
  EXPECT_GT(sum_plug_in / tr - truth, 0.8 * static_cast<double>(p) * tau * tau / pairs);
}

TEST(Estimation, no_information_is_an_unbounded_bound_not_a_number) {
  CounterRng rng(RandomStream{23, Stream::kImagingNoise, 0, 0});
  const int64_t p = 6, n = 100;
  const Eigen::MatrixXd k = SampleCovariance(p, n, rng);
  // A signal that does not change with depth: zero derivative.
  const FisherInformation none = FisherFromImages(Eigen::MatrixXd::Zero(p, 1), {}, 0, k, n - 1);
  EXPECT_FALSE(none.Alone(0).bounded);
  EXPECT_TRUE(none.Alone(0).ci_high_unbounded);
  // Depth and offset that move the image the same way: each alone is bounded, each with the
  // other unknown is not.
  Eigen::MatrixXd d(p, 2);
  d.col(0) = Signal(p, 1.0, 0.2);
  d.col(1) = 2 * d.col(0);
  const FisherInformation same = FisherFromImages(d, {}, 0, k, n - 1);
  EXPECT_TRUE(same.Alone(0).bounded);
  EXPECT_FALSE(same.Marginal(0).bounded);
  EXPECT_FALSE(same.Marginal(1).bounded);
  // An offset the images say nothing about costs nothing when unknown.
  d.col(1).setZero();
  const FisherInformation blind = FisherFromImages(d, {}, 0, k, n - 1);
  EXPECT_NEAR(blind.Marginal(0).variance, blind.Alone(0).variance, 1e-12);
}

TEST(Estimation, the_linear_estimator_reaches_the_linear_minimum_mean_squared_error) {
  // theta ~ U(-1, 1) (variance 1/3), g = theta d + white unit noise: the LMMSE estimator's
  // mean squared error is var / (1 + var J), J = |d|^2.
  const int64_t p = 6, train = 4000, test = 8000;
  const Eigen::VectorXd d = Signal(p, 0.8, 0.1);
  CounterRng rng(RandomStream{24, Stream::kImagingNoise, 0, 0});
  auto draw = [&](double* theta) {
    *theta = 2 * rng.Uniform() - 1;
    Eigen::VectorXd g(p);
    for (Eigen::Index k = 0; k < p; ++k) g[k] = *theta * d[k] + rng.Normal();
    return g;
  };
  ClassMoments joint(p + 1);
  for (int64_t i = 0; i < train; ++i) {
    double theta = 0;
    const Eigen::VectorXd g = draw(&theta);
    Eigen::VectorXd x(p + 1);
    x << theta, g;
    joint.Add(x);
  }
  const LinearEstimator e = TrainLinearEstimator(joint.mean(), joint.Covariance(), 1);
  std::vector<double> estimates, truths;
  for (int64_t i = 0; i < test; ++i) {
    double theta = 0;
    const Eigen::VectorXd g = draw(&theta);
    estimates.push_back(e(g)[0]);
    truths.push_back(theta);
  }
  const EstimationError err = ErrorOf(estimates, truths);
  const double var = 1.0 / 3, lmmse = var / (1 + var * d.squaredNorm());
  EXPECT_NEAR(err.rmse, std::sqrt(lmmse), 4 * err.rmse_se + 0.005);
  EXPECT_NEAR(err.bias, 0, 4 * err.bias_se);
}

// A mean image with a cubic dependence on depth d and on a nuisance u:
// mu(d, u) = d a + d^3 b / 8 + u e + u^2 f / 2 + u^3 z / 6 + d u q (the last term is what the
// model's linear interpolation of the nuisance's slope between depths reproduces exactly).
struct CubicScene {
  Eigen::VectorXd a, b, e, f, z, q;
  explicit CubicScene(int64_t p)
      : a(Signal(p, 2.0, 0.4)),
        b(Signal(p, 0.3, 1.3)),
        e(Signal(p, 1.5, 2.1)),
        f(Signal(p, 0.4, 0.2)),
        z(Signal(p, 0.5, 1.7)),
        q(Signal(p, 0.2, 2.9)) {}
  Eigen::VectorXd Mean(double d, double u) const {
    return d * a + d * d * d / 8 * b + u * e + u * u / 2 * f + u * u * u / 6 * z + d * u * q;
  }
  SmoothMeanModel Model(const std::vector<double>& depths) const {
    std::vector<SmoothMeanModel::Reference> refs;
    for (double d : depths) {
      SmoothMeanModel::Reference r;
      r.mean = Mean(d, 0);
      r.slope.resize(a.size(), 2);
      r.slope.col(0) = a + 3 * d * d / 8 * b;
      r.slope.col(1) = e + d * q;
      r.curvature = Eigen::MatrixXd::Zero(a.size(), 2);
      r.curvature.col(1) = f;
      r.third = Eigen::MatrixXd::Zero(a.size(), 2);
      r.third.col(1) = z;
      refs.push_back(r);
    }
    return SmoothMeanModel(depths, refs, {0.0, 0.0});
  }
  // The Fisher information at (d, u) for unit white noise.
  Eigen::Matrix2d Information(double d, double u) const {
    Eigen::MatrixXd dm(a.size(), 2);
    dm.col(0) = a + 3 * d * d / 8 * b + u * q;
    dm.col(1) = e + u * f + u * u / 2 * z + d * q;
    return dm.transpose() * dm;
  }
};

TEST(Estimation, the_smooth_mean_model_is_exact_for_cubics_in_depth_and_in_nuisances) {
  const CubicScene scene(7);
  const SmoothMeanModel model = scene.Model({-2.0, -0.5, 1.0, 2.0});
  for (double d : {-2.0, -1.7, -0.5, 0.3, 1.0, 1.99, 2.0})
    for (double u : {-1.0, 0.0, 0.6}) {
      Eigen::VectorXd theta(2);
      theta << d, u;
      EXPECT_LT((model.Mean(theta) - scene.Mean(d, u)).norm(), 1e-12 * scene.Mean(d, u).norm())
          << d << " " << u;
      // Its derivatives, against central differences of the exact mean.
      const SmoothMeanModel::Coefficients c = model.CoefficientsAt(theta);
      const Eigen::MatrixXd dmu = model.basis().middleCols(c.first, c.c.size()) * c.dc;
      const double h = 1e-5;
      if (d > -2 + h && d < 2 - h) {
        const Eigen::VectorXd dd = (scene.Mean(d + h, u) - scene.Mean(d - h, u)) / (2 * h);
        EXPECT_LT((dmu.col(0) - dd).norm(), 1e-6 * dd.norm()) << d;
      }
      const Eigen::VectorXd du = (scene.Mean(d, u + h) - scene.Mean(d, u - h)) / (2 * h);
      EXPECT_LT((dmu.col(1) - du).norm(), 1e-6 * du.norm()) << d;
    }
}

TEST(Estimation, the_maximum_likelihood_estimator_is_unbiased_and_attains_the_bound) {
  // Unit white noise around a mean that is nonlinear in depth and in the nuisance: away from
  // the range's ends the estimator is the maximum-likelihood estimate, unbiased, with the
  // variance [J^-1]_00 of the depth with the nuisance unknown, and never better.
  const int64_t p = 16, test = 4000;
  const CubicScene scene(p);
  const MaximumLikelihoodEstimator ml(scene.Model({-2.0, -1.0, 0.0, 1.0, 2.0}),
                                      {{-2.0, 2.0}, {-1.0, 1.0}}, Eigen::MatrixXd::Identity(p, p));
  CounterRng rng(RandomStream{25, Stream::kImagingNoise, 0, 0});
  for (const double depth : {-0.6, 0.5}) {
    const double u = 0.3;
    std::vector<double> estimates, truths;
    double nuisance = 0;
    for (int64_t i = 0; i < test; ++i) {
      Eigen::VectorXd g = scene.Mean(depth, u);
      for (Eigen::Index k = 0; k < p; ++k) g[k] += rng.Normal();
      const Eigen::VectorXd theta = ml(g);
      estimates.push_back(theta[0]);
      truths.push_back(depth);
      nuisance += theta[1] / test;
    }
    const EstimationError err = ErrorOf(estimates, truths);
    const double bound = std::sqrt(scene.Information(depth, u).inverse()(0, 0));
    ASSERT_LT(bound, 0.25);  // well inside the range: clamping does not help
    EXPECT_NEAR(err.rmse / bound, 1.0, 0.06) << depth;
    EXPECT_GT(err.rmse, bound - 4 * err.rmse_se) << depth;
    EXPECT_NEAR(err.bias, 0, 4 * err.bias_se) << depth;
    EXPECT_NEAR(nuisance, u, 0.02) << depth;
  }
  // Noiseless images give their parameters back.
  for (const auto& [d, u] : {std::pair{-1.3, 0.7}, {0.2, -0.4}, {1.8, 0.0}}) {
    const Eigen::VectorXd theta = ml(scene.Mean(d, u));
    EXPECT_NEAR(theta[0], d, 1e-6);
    EXPECT_NEAR(theta[1], u, 1e-6);
  }
}

TEST(Estimation, the_bound_ratio_interval_covers_at_its_confidence) {
  // Two inputs from the same images, one inside the other (as one eye's pixels are inside the
  // stereo pair's): the ratio of their bounds has a joint interval that covers the truth in at
  // least 95 % of trials, whatever the dependence.
  const int64_t p = 8, n = 50, trials = 400;
  const Eigen::VectorXd d = Signal(p, 0.5, 0.3);
  const double truth = std::sqrt(1 / d.squaredNorm()) / std::sqrt(1 / d.head(4).squaredNorm());
  int covered = 0;
  CounterRng rng(RandomStream{27, Stream::kImagingNoise, 0, 0});
  for (int64_t t = 0; t < trials; ++t) {
    const Eigen::MatrixXd k = SampleCovariance(p, n, rng);
    const FisherInformation all = FisherFromImages(d, {}, 1, k, n - 1, 0.95);
    const FisherInformation half =
        FisherFromImages(d.head(4), {}, 1, k.topLeftCorner(4, 4), n - 1, 0.95);
    const BoundRatio r = MarginalBoundRatio(all, half, 0, 0.95);
    ASSERT_TRUE(r.defined);
    EXPECT_LE(r.ci_low, r.ratio);
    EXPECT_GE(r.ci_high, r.ratio);
    covered += r.ci_low <= truth && truth <= r.ci_high;
  }
  EXPECT_GE(covered, 0.95 * trials - 2 * std::sqrt(0.05 * 0.95 * trials));
}

TEST(Estimation, paired_mse_differences_use_the_per_image_differences) {
  // b's errors are a's plus a fixed 0.1 on every image: MSE_b - MSE_a = 0.2 mean(err_a) + 0.01.
  CounterRng rng(RandomStream{26, Stream::kImagingNoise, 0, 0});
  std::vector<double> truth, a, b;
  for (int i = 0; i < 2000; ++i) {
    truth.push_back(rng.Uniform());
    a.push_back(truth.back() + 0.3 * rng.Normal());
    b.push_back(a.back() + 0.1);
  }
  double mean_error = 0;
  for (size_t i = 0; i < a.size(); ++i) mean_error += (a[i] - truth[i]) / 2000;
  const Difference paired = CompareMse(b, truth, a, truth, true, 0.95);
  EXPECT_NEAR(paired.estimate, 0.2 * mean_error + 0.01, 1e-12);
  const Difference unpaired = CompareMse(b, truth, a, truth, false, 0.95);
  EXPECT_NEAR(unpaired.estimate, paired.estimate, 1e-12);
  // Per image the difference is 0.2 err_i + 0.01: its standard error is 0.2 sd(err) / sqrt(n),
  // far sharper than independent samples' would be.
  double ss = 0;
  for (size_t i = 0; i < a.size(); ++i) ss += std::pow(a[i] - truth[i] - mean_error, 2);
  EXPECT_NEAR(paired.standard_error, 0.2 * std::sqrt(ss / 1999) / std::sqrt(2000.0), 1e-12);
  EXPECT_LT(paired.standard_error, 0.5 * unpaired.standard_error);
  EXPECT_LT(paired.ci_low, paired.estimate);
  EXPECT_GT(paired.ci_high, paired.estimate);
  // Identical estimates: exactly no difference.
  const Difference same = CompareMse(a, truth, a, truth, true, 0.95);
  EXPECT_EQ(same.estimate, 0);
  EXPECT_EQ(same.p_value, 1);
}

}  // namespace
}  // namespace stereobs::stats
