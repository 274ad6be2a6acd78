#include "stereobs/stats/human_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "stereobs/stats/mrmc.h"

namespace stereobs::stats {
namespace {

TEST(TwoAfc, exact_interval_matches_its_closed_forms_and_published_values) {
  // No correct answer: the upper end solves (1 - p)^n = alpha / 2; all correct: p^n = alpha / 2.
  const TwoAfc none = TwoAfcFigures(0, 20, 0.95);
  EXPECT_EQ(none.ci_low, 0);
  EXPECT_NEAR(none.ci_high, 1 - std::pow(0.025, 1.0 / 20), 1e-12);
  const TwoAfc all = TwoAfcFigures(20, 20, 0.95);
  EXPECT_NEAR(all.ci_low, std::pow(0.025, 1.0 / 20), 1e-12);
  EXPECT_EQ(all.ci_high, 1);
  // 7 of 10: Clopper and Pearson's interval (0.3475, 0.9333), as tabulated.
  const TwoAfc seven = TwoAfcFigures(7, 10, 0.95);
  EXPECT_NEAR(seven.ci_low, 0.3475, 5e-5);
  EXPECT_NEAR(seven.ci_high, 0.9333, 5e-5);
  // d' = sqrt 2 Phi^-1(PC): PC 0.76 is d' 0.99886 (Phi^-1(0.76) = 0.706303).
  EXPECT_NEAR(TwoAfcFigures(76, 100, 0.95).d_prime, std::sqrt(2.0) * 0.7063026, 1e-6);
  EXPECT_EQ(TwoAfcFigures(50, 100, 0.95).d_prime, 0);
}

TEST(TwoAfc, the_interval_covers_the_truth_as_often_as_it_says) {
  std::mt19937_64 engine(3);
  std::bernoulli_distribution trial(0.8);
  int covered = 0;
  const int runs = 2000;
  for (int r = 0; r < runs; ++r) {
    int k = 0;
    for (int i = 0; i < 40; ++i) k += trial(engine);
    const TwoAfc f = TwoAfcFigures(k, 40, 0.95);
    covered += f.ci_low <= 0.8 && 0.8 <= f.ci_high;
  }
  // Clopper-Pearson is conservative: at least the nominal 95 % (less 3 standard errors).
  EXPECT_GE(covered, static_cast<int>(runs * (0.95 - 3 * std::sqrt(0.95 * 0.05 / runs))));
}

TEST(ChoAuc, matches_a_simulation_of_the_observer_with_its_internal_noise) {
  // Three channels with correlated Gaussian noise, a known mean difference.
  Eigen::MatrixXd k(3, 3);
  k << 2.0, 0.6, 0.2, 0.6, 1.5, 0.4, 0.2, 0.4, 1.0;
  Eigen::VectorXd ds(3);
  ds << 0.8, 0.5, 0.3;
  const double eps = 0.7;
  Eigen::MatrixXd ke = k;
  ke.diagonal() *= 1 + eps;
  const Eigen::VectorXd w = ke.ldlt().solve(ds);
  const double noise_sd = std::sqrt(eps * w.cwiseAbs2().dot(k.diagonal()));
  const Eigen::MatrixXd l = k.llt().matrixL();
  std::mt19937_64 engine(11);
  std::normal_distribution<double> z;
  std::vector<double> absent, present;
  for (int i = 0; i < 20000; ++i)
    for (int h = 0; h < 2; ++h) {
      Eigen::VectorXd x(3);
      for (int j = 0; j < 3; ++j) x[j] = z(engine);
      const Eigen::VectorXd f = l * x + (h ? ds : Eigen::VectorXd::Zero(3));
      (h ? present : absent).push_back(w.dot(f) + noise_sd * z(engine));
    }
  const double simulated = EmpiricalAuc(present, absent);
  // The standard error of an AUC near 0.65 from 20000 + 20000 draws is about 0.003.
  EXPECT_NEAR(ChoAuc(k, ds, eps), simulated, 0.01);
  EXPECT_GT(ChoAuc(k, ds, 0), ChoAuc(k, ds, eps));
  EXPECT_GT(ChoAuc(k, ds, eps), ChoAuc(k, ds, 5 * eps));
}

TEST(CalibrateInternalNoise, recovers_the_noise_of_simulated_readers) {
  // Readers who are the CHO with internal noise 0.5, each with their own noise, on 400 + 400
  // cases: their mean AUC calibrates back to eps near 0.5, and the target's interval to an
  // interval of eps around it.
  Eigen::MatrixXd k(2, 2);
  k << 1.0, 0.3, 0.3, 1.0;
  Eigen::VectorXd ds(2);
  ds << 0.9, 0.6;
  const double truth = 0.5;
  const double auc = ChoAuc(k, ds, truth);
  const InternalNoiseFit at_truth = CalibrateInternalNoise(k, ds, auc, auc - 0.02, auc + 0.02);
  EXPECT_NEAR(at_truth.eps, truth, 1e-6);
  EXPECT_LT(at_truth.eps_low, truth);
  EXPECT_GT(at_truth.eps_high, truth);
  EXPECT_NEAR(ChoAuc(k, ds, at_truth.eps_low), auc + 0.02, 1e-9);

  Eigen::MatrixXd ke = k;
  ke.diagonal() *= 1 + truth;
  const Eigen::VectorXd w = ke.ldlt().solve(ds);
  const double noise_sd = std::sqrt(truth * w.cwiseAbs2().dot(k.diagonal()));
  const Eigen::MatrixXd l = k.llt().matrixL();
  std::mt19937_64 engine(5);
  std::normal_distribution<double> z;
  double mean = 0;
  const int readers = 6;
  for (int r = 0; r < readers; ++r) {
    std::vector<double> absent, present;
    for (int i = 0; i < 400; ++i)
      for (int h = 0; h < 2; ++h) {
        const Eigen::VectorXd f =
            l * Eigen::Vector2d(z(engine), z(engine)) + (h ? ds : Eigen::VectorXd::Zero(2));
        (h ? present : absent).push_back(w.dot(f) + noise_sd * z(engine));
      }
    mean += EmpiricalAuc(present, absent) / readers;
  }
  const InternalNoiseFit fit = CalibrateInternalNoise(k, ds, mean, mean - 0.02, mean + 0.02);
  EXPECT_LT(fit.eps_low, truth);
  EXPECT_GT(fit.eps_high, truth);
  EXPECT_NEAR(fit.eps, truth, 0.2);
  // Readers better than the noiseless observer: eps 0, said.
  const InternalNoiseFit ceiling = CalibrateInternalNoise(k, ds, 0.99, 0.98, 0.995);
  EXPECT_TRUE(ceiling.at_ceiling);
  EXPECT_EQ(ceiling.eps, 0);
  EXPECT_TRUE(std::isinf(CalibrateInternalNoise(k, ds, 0.5, 0.45, 0.55).eps));
}

// A model whose statistic is N(0, 1) or N(d, 1), and a reader who sees it through added noise
// of variance s^2: the reader's d' is d / sqrt(1 + s^2), and the efficiency 1 / (1 + s^2).
TEST(Efficiency, of_a_noisy_copy_of_the_model_is_its_known_share) {
  const double d = 1.5, s = 0.8, expected = 1 / (1 + s * s);
  std::mt19937_64 engine(7);
  std::normal_distribution<double> z;
  int covered = 0;
  const int runs = 40;
  double mean = 0;
  for (int r = 0; r < runs; ++r) {
    std::vector<double> model, reader;
    std::vector<int> truth;
    for (int i = 0; i < 300; ++i)
      for (int h = 0; h < 2; ++h) {
        const double t = z(engine) + (h ? d : 0);
        model.push_back(t);
        reader.push_back(t + s * z(engine));
        truth.push_back(h);
      }
    const Efficiency e = RatingEfficiency(reader, model, truth, 0.95, 400, 1 + r);
    covered += e.ci_low <= expected && expected <= e.ci_high;
    mean += e.value / runs;
  }
  EXPECT_NEAR(mean, expected, 0.03);
  EXPECT_GE(covered, 33);  // 95 % of 40 is 38; the binomial's 3 s.d. below is about 34
}

TEST(Efficiency, two_afc_of_a_noisy_copy_is_its_known_share) {
  const double d = 1.2, s = 0.7, expected = 1 / (1 + s * s);
  std::mt19937_64 engine(9);
  std::normal_distribution<double> z;
  std::vector<double> model, reader;
  for (int i = 0; i < 20000; ++i) {
    // One trial: the signal interval's statistic minus the other's.
    const double present = z(engine) + d, absent = z(engine);
    model.push_back(present > absent ? 1 : 0);
    reader.push_back(present + s * z(engine) > absent + s * z(engine) ? 1 : 0);
  }
  const Efficiency e = TwoAfcEfficiency(reader, model, 0.95, 200, 3);
  EXPECT_NEAR(e.value, expected, 0.03);
  EXPECT_LT(e.ci_low, e.value);
  EXPECT_GT(e.ci_high, e.value);
}

}  // namespace
}  // namespace stereobs::stats
