// Estimation of signal parameters (depth, lateral offset, amplitude) from images, under the
// Gaussian approximation of the data: g ~ N(mu(theta), K) (Barrett & Myers, Foundations of
// Image Science, 2004, ch. 13-14).
//
//   Fisher information  J = D^T K^-1 D, D = d mu / d theta (p x m), the mean derivatives
//   Cramer-Rao bound    Var(theta_k hat) >= [J^-1]_kk for an unbiased estimator; with the
//                       other parameters known, 1 / J_kk
//
// From images: K is a sample covariance with nu degrees of freedom, D a mean of N paired
// finite differences (same background, theta +- h). The plug-in D^T K^-1 D is biased upward by
// the inverse of the sample covariance and by the noise of D; FisherFromImages corrects both,
// and gives the bound an interval that is exact for Gaussian data and an exactly known D
// (the linear x-ray chain).
//
//   FisherInformation f = FisherFromImages(d_mean, derivative_scatter, n_derivatives,
//                                          covariance, nu, 0.95);
//   CramerRaoBound depth = f.Marginal(0);   // depth with the offset unknown
//   CramerRaoBound alone = f.Alone(0);      // depth with the offset known
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <utility>
#include <vector>

#include "stereobs/stats/comparison.h"

namespace stereobs::stats {

// A lower bound on an unbiased estimator's standard deviation, with its interval; unbounded
// when the images hold no information about the parameter (reported as such, never as a
// number).
struct CramerRaoBound {
  bool bounded = false;
  double variance = 0;  // [J^-1]_kk (corrected J)
  double std_dev = 0;   // sqrt(variance)
  double ci_low = 0;    // interval for std_dev; ci_high is infinite when the interval
  double ci_high = 0;   //   reaches zero information
  bool ci_high_unbounded = false;
  double confidence = 0.95;
};

class FisherInformation {
 public:
  // `plug_in`: D^T K^-1 D; `corrected`: its bias-corrected version; `nu`, `p`: the
  // covariance's degrees of freedom and dimension (for the intervals).
  FisherInformation(Eigen::MatrixXd plug_in, Eigen::MatrixXd corrected, int64_t nu, int64_t p,
                    double confidence);
  // The same information, its intervals at another confidence.
  FisherInformation WithConfidence(double confidence) const {
    return FisherInformation(plug_in_, corrected_, nu_, p_, confidence);
  }

  const Eigen::MatrixXd& plug_in() const { return plug_in_; }
  const Eigen::MatrixXd& corrected() const { return corrected_; }
  // Parameter k with all others unknown: [J^-1]_kk, never below the bound alone.
  CramerRaoBound Marginal(int k) const;
  // Parameter k with all others known: 1 / J_kk.
  CramerRaoBound Alone(int k) const;

 private:
  // The bound of information `information` (corrected) whose plug-in is `plug_in`, from a
  // Schur complement of dimension m of the whole.
  CramerRaoBound Bound(double information, double plug_in, int64_t m) const;

  Eigen::MatrixXd plug_in_, corrected_;
  int64_t nu_, p_;
  double confidence_;
};

// The ratio of two bounds' standard deviations on parameter k with the others unknown, a / b
// (the stereo pair against one eye: below 1, stereo knows the depth better). Its interval holds
// at `confidence` whatever the dependence of the two estimates (they come from the same images):
// it joins the two bounds' own intervals at 1 - (1 - confidence) / 2 each (Bonferroni), so it
// is conservative.
struct BoundRatio {
  bool defined = false;  // both bounds bounded
  double ratio = 0, ci_low = 0, ci_high = 0;
  bool ci_high_unbounded = false;
  double confidence = 0.95;
};
BoundRatio MarginalBoundRatio(const FisherInformation& a, const FisherInformation& b, int k,
                              double confidence);

// The Fisher information from images.
//   d_mean:       p x m, the mean over N images of the paired finite differences
//                 (g(theta + h e_k) - g(theta - h e_k)) / 2h, column k for parameter k;
//   d_scatter:    m x m blocks of the derivatives' scatter: d_scatter[k][l] =
//                 sum_i (d_ik - d_mean_k)(d_il - d_mean_l)^T (p x p), or empty when the
//                 derivatives are the same in every image (a linear chain);
//   n_derivatives: N;
//   covariance:   K, a sample covariance with nu degrees of freedom (p x p).
// Corrections: E[K^-1 hat] = nu / (nu - p - 1) K^-1 (Wishart), and
// E[D hat^T A D hat] = D^T A D + tr(A Cov(D hat)), Cov(D hat) = scatter / (N (N - 1)).
// An Error when nu <= p + 1 or K is singular.
FisherInformation FisherFromImages(const Eigen::MatrixXd& d_mean,
                                   const std::vector<std::vector<Eigen::MatrixXd>>& d_scatter,
                                   int64_t n_derivatives, const Eigen::MatrixXd& covariance,
                                   int64_t nu, double confidence = 0.95);

// The linear (Wiener, Gauss-Markov) estimator theta hat = E theta + C_tg C_g^-1 (g - E g),
// trained on images with known parameters: the moments of the joint vector (theta, g), the
// m parameters first.
struct LinearEstimator {
  Eigen::VectorXd theta_mean, g_mean;
  Eigen::MatrixXd gain;  // m x p: C_tg C_g^-1

  Eigen::VectorXd operator()(const Eigen::VectorXd& g) const {
    return theta_mean + gain * (g - g_mean);
  }
};
// `mean` and `covariance` of the joint vector (theta, g); an Error when C_g is singular.
LinearEstimator TrainLinearEstimator(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance,
                                     int m);

// A smooth model of the mean image mu(theta) over the depth range, from what the reference
// depths d_0 < ... < d_{P-1} measured: the mean mu_j at the nuisances' centres c, its
// derivatives D_jk = d mu / d theta_k and, for each nuisance, its second and third derivatives
// C_jk, E_jk. On [d_j, d_j+1], with t the fraction of the way and u_k = theta_k - c_k:
//
//   mu(theta) = Hermite cubic through (mu_j, D_j0), (mu_j+1, D_j+1,0) in depth
//             + sum_k over nuisances [(1 - t) n_jk(u_k) + t n_j+1,k(u_k)],
//   n_jk(u) = u D_jk + u^2 / 2 C_jk + u^3 / 6 E_jk
//
// a linear combination B c(theta) of the P (3m - 1) measured vectors, whose coefficients
// c(theta) and their derivatives are known in closed form. Depth outside [d_0, d_P-1] is held at
// the nearest end. (The estimation task fits each n_jk through the means at the nuisance's
// range ends and the slope at its centre.)
class SmoothMeanModel {
 public:
  struct Reference {
    Eigen::VectorXd mean;       // mu_j (p)
    Eigen::MatrixXd slope;      // p x m: D_jk, depth first
    Eigen::MatrixXd curvature;  // p x m: C_jk; column 0 (depth) is not used
    Eigen::MatrixXd third;      // p x m: E_jk; column 0 (depth) is not used
  };
  // `depths` rising (at least two), one reference each; `centres` the m parameters' centres
  // (the depth's is not used).
  SmoothMeanModel(std::vector<double> depths, std::vector<Reference> references,
                  std::vector<double> centres);

  Eigen::Index dimension() const { return basis_.rows(); }
  int parameters() const { return m_; }
  const std::vector<double>& depths() const { return depths_; }
  // All P (3m - 1) measured vectors, block j = [mu_j, D_j0..D_j,m-1, C_j1..C_j,m-1,
  // E_j1..E_j,m-1].
  const Eigen::MatrixXd& basis() const { return basis_; }
  // The interval j of theta's depth, its blocks' coefficients (blocks j and j + 1) and their
  // derivatives in theta (one column per parameter).
  struct Coefficients {
    Eigen::Index first = 0;  // column of basis() where they start
    Eigen::VectorXd c;
    Eigen::MatrixXd dc;
  };
  Coefficients CoefficientsAt(const Eigen::VectorXd& theta) const;
  Eigen::VectorXd Mean(const Eigen::VectorXd& theta) const;

 private:
  std::vector<double> depths_, centres_;
  int m_ = 1;
  Eigen::MatrixXd basis_;
};

// The maximum-likelihood estimator of all parameters jointly, on the Gaussian log-likelihood
// l(theta) = -1/2 (g - mu(theta))^T K^-1 (g - mu(theta)) with mu(theta) a SmoothMeanModel and
// theta in a box (the parameters' ranges). With W = K^-1 B and G = B^T K^-1 B, l(theta) =
// c^T W^T g - 1/2 c^T G c + const: one projection of the image (P (3m - 1) dot products), then
// everything in the coefficients. It starts at the best point of a grid (depth at an eighth of
// the reference spacing, each nuisance at 5 values across its range) and climbs by projected
// Gauss-Newton steps on the linearized mean, halving a step that does not raise l.
class MaximumLikelihoodEstimator {
 public:
  // `ranges[k]` = [lo, hi] of parameter k (depth first; its range is the model's depths').
  // An Error when K is singular.
  MaximumLikelihoodEstimator(SmoothMeanModel model, std::vector<std::pair<double, double>> ranges,
                             const Eigen::MatrixXd& covariance);
  // The estimate of every parameter, depth first.
  Eigen::VectorXd operator()(const Eigen::VectorXd& g) const;

 private:
  double LogLikelihood(const Eigen::VectorXd& projection, const Eigen::VectorXd& theta) const;

  SmoothMeanModel model_;
  std::vector<std::pair<double, double>> ranges_;
  Eigen::MatrixXd weights_;  // W = K^-1 B
  Eigen::MatrixXd gram_;     // G = B^T K^-1 B
  std::vector<Eigen::VectorXd> grid_;
};

// Bias, RMSE and their standard errors of estimates against true values.
struct EstimationError {
  double bias = 0, bias_se = 0;
  double rmse = 0, rmse_se = 0;  // the delta method on the mean squared error
  int64_t n = 0;
};
EstimationError ErrorOf(const std::vector<double>& estimates, const std::vector<double>& truths);

// The difference of two estimators' mean squared errors, a minus b, with a normal interval and
// a two-sided p-value for "no difference". Paired: both estimated the same images (the same
// true values), and the per-image differences of squared errors give the variance; unpaired:
// the variances add.
Difference CompareMse(const std::vector<double>& estimates_a, const std::vector<double>& truths_a,
                      const std::vector<double>& estimates_b, const std::vector<double>& truths_b,
                      bool paired, double confidence);

}  // namespace stereobs::stats
