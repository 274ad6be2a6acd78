// People and model observers on the same cases (docs/readers.md#what-the-analysis-reports):
// two-alternative forced choice, the efficiency of a reader against a model observer, and the
// internal noise that makes a channelized Hotelling observer as good as the readers.
//
//   TwoAfc f = TwoAfcFigures(41, 50, 0.95);         // PC 0.82 [0.686, 0.914], d' = 1.29
//   Efficiency e = RatingEfficiency(human, model, truth, 0.95, 2000, 1);
//   InternalNoiseFit c = CalibrateInternalNoise(K, ds, 0.81, 0.76, 0.86);
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <vector>

namespace stereobs::stats {

// d' = sqrt(2) Phi^-1(p): the detectability of a Gaussian observer whose AUC, or 2AFC
// proportion correct, is p (infinite at 0 and 1).
double DPrime(double p);

// A reader's 2AFC trials: the proportion correct with its exact (Clopper-Pearson) interval,
// and d' with the interval's endpoints carried through DPrime (monotone).
struct TwoAfc {
  int64_t correct = 0, trials = 0;
  double pc = 0, ci_low = 0, ci_high = 0;
  double d_prime = 0, d_low = 0, d_high = 0;
};
TwoAfc TwoAfcFigures(int64_t correct, int64_t trials, double confidence);

// (d'_reader / d'_model)^2 on the same cases, signed as d'_reader, with a percentile interval
// from `resamples` bootstrap draws of the cases (stratified by truth; 2AFC: of the trials),
// every resample shared by reader and model so that the pairing is kept. A figure of 0 or 1
// (infinite d') is pulled in by half a case pair.
struct Efficiency {
  double value = 0, ci_low = 0, ci_high = 0;
  double reader_d = 0, model_d = 0;
  int64_t resamples = 0;
};
// Ratings of the same cases; truth[i] 1 for a present case.
Efficiency RatingEfficiency(const std::vector<double>& reader, const std::vector<double>& model,
                            const std::vector<int>& truth, double confidence, int64_t resamples,
                            uint64_t seed);
// Per trial: 1 correct, 0 wrong (the model: 1/2 for a tie).
Efficiency TwoAfcEfficiency(const std::vector<double>& reader, const std::vector<double>& model,
                            double confidence, int64_t resamples, uint64_t seed);

// The channelized Hotelling observer with internal noise eps (observer.internal_noise): the
// template w = (K + eps diag K)^-1 ds and the statistic's noise of variance eps sum w_j^2 K_jj
// give SNR^2 = (w^T ds)^2 / (w^T K w + eps sum w_j^2 K_jj) and AUC = Phi(SNR / sqrt 2). K is
// the channel covariance, ds the channels' mean difference.
double ChoAuc(const Eigen::MatrixXd& k, const Eigen::VectorXd& ds, double eps);
// The eps at which ChoAuc equals the readers' mean AUC `target`, and the interval of eps that
// the target's interval [low, high] maps to (ChoAuc falls as eps grows). eps is 0 when the
// readers reach the observer without internal noise (at_ceiling) and infinite when they are
// at chance.
struct InternalNoiseFit {
  double eps = 0, eps_low = 0, eps_high = 0;
  double auc_without_noise = 0;
  bool at_ceiling = false;
};
InternalNoiseFit CalibrateInternalNoise(const Eigen::MatrixXd& k, const Eigen::VectorXd& ds,
                                        double target, double low, double high);

}  // namespace stereobs::stats
