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
#include <vector>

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

// The scanning maximum-likelihood estimator of one parameter: the Gaussian log-likelihood
// l = -1/2 (g - mu)^T K^-1 (g - mu) over a grid of candidates, maximized on the grid and refined
// by the vertex of the parabola through the best point and its neighbours (clamped to the
// neighbours' interval; at the grid's ends, the end). With nuisance parameters the grid has
// rows, one per nuisance value: the best row's parabola gives the estimate.
class ScanningEstimator {
 public:
  // `grid` rising; `means[j]` = mu(grid[j]); `covariance` K. An Error when K is singular.
  ScanningEstimator(std::vector<double> grid, const std::vector<Eigen::VectorXd>& means,
                    const Eigen::MatrixXd& covariance);
  // `rows[r][j]` = mu(grid[j], nuisance value r).
  ScanningEstimator(std::vector<double> grid, const std::vector<std::vector<Eigen::VectorXd>>& rows,
                    const Eigen::MatrixXd& covariance);
  double operator()(const Eigen::VectorXd& g) const;
  const std::vector<double>& grid() const { return grid_; }

 private:
  std::vector<double> grid_;
  Eigen::Index rows_ = 1;
  // l(theta_j) = w_j^T g + c_j, w_j = K^-1 mu_j, c_j = -1/2 mu_j^T K^-1 mu_j (the g^T K^-1 g
  // term is the same for every candidate); column r J + j for row r.
  Eigen::MatrixXd templates_;  // p x (rows J)
  Eigen::VectorXd offsets_;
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
struct MseDifference {
  double estimate = 0, standard_error = 0, ci_low = 0, ci_high = 0, p_value = 1;
  bool paired = true;
  double confidence = 0.95;
};
MseDifference CompareMse(const std::vector<double>& estimates_a,
                         const std::vector<double>& truths_a,
                         const std::vector<double>& estimates_b,
                         const std::vector<double>& truths_b, bool paired, double confidence);

}  // namespace stereobs::stats
