#include "stereobs/stats/human_model.h"

#include <algorithm>
#include <boost/math/distributions/beta.hpp>
#include <boost/math/distributions/normal.hpp>
#include <cmath>
#include <limits>
#include <random>

#include "stereobs/core/check.h"
#include "stereobs/core/error.h"
#include "stereobs/stats/mrmc.h"

namespace stereobs::stats {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double Phi(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

// An index in [0, n) from the engine's raw output (unbiased, and the same on every standard
// library, unlike std::uniform_int_distribution).
size_t Draw(std::mt19937_64& engine, size_t n) {
  const uint64_t limit = UINT64_MAX - UINT64_MAX % n;
  uint64_t r;
  do r = engine();
  while (r >= limit);
  return static_cast<size_t>(r % n);
}

double Percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const size_t i = static_cast<size_t>(std::floor(pos));
  const double f = pos - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

// DPrime of a figure that cannot be 0 or 1 by more than half of `pairs` (the resolution of an
// empirical AUC or a proportion).
double FiniteDPrime(double p, double pairs) {
  const double half = 0.5 / pairs;
  return DPrime(std::clamp(p, half, 1 - half));
}

double SignedRatio(double reader, double model) {
  const double r = reader / model;
  return (reader < 0 ? -1 : 1) * r * r;
}

Efficiency Summarize(double reader_d, double model_d, std::vector<double> draws,
                     double confidence) {
  Efficiency e;
  e.reader_d = reader_d;
  e.model_d = model_d;
  e.value = SignedRatio(reader_d, model_d);
  e.resamples = static_cast<int64_t>(draws.size());
  const double alpha = 1 - confidence;
  e.ci_low = Percentile(draws, alpha / 2);
  e.ci_high = Percentile(draws, 1 - alpha / 2);
  return e;
}

}  // namespace

double DPrime(double p) {
  if (p <= 0) return -kInf;
  if (p >= 1) return kInf;
  return std::sqrt(2.0) * boost::math::quantile(boost::math::normal(), p);
}

TwoAfc TwoAfcFigures(int64_t correct, int64_t trials, double confidence) {
  if (trials < 1 || correct < 0 || correct > trials)
    throw Error("2AFC: " + std::to_string(correct) + " correct of " + std::to_string(trials) +
                " trials");
  TwoAfc f;
  f.correct = correct;
  f.trials = trials;
  const double k = static_cast<double>(correct), n = static_cast<double>(trials);
  const double alpha = 1 - confidence;
  f.pc = k / n;
  f.ci_low = correct == 0
                 ? 0.0
                 : boost::math::quantile(boost::math::beta_distribution<>(k, n - k + 1), alpha / 2);
  f.ci_high =
      correct == trials
          ? 1.0
          : boost::math::quantile(boost::math::beta_distribution<>(k + 1, n - k), 1 - alpha / 2);
  f.d_prime = DPrime(f.pc);
  f.d_low = DPrime(f.ci_low);
  f.d_high = DPrime(f.ci_high);
  return f;
}

Efficiency RatingEfficiency(const std::vector<double>& reader, const std::vector<double>& model,
                            const std::vector<int>& truth, double confidence, int64_t resamples,
                            uint64_t seed) {
  STEREOBS_CHECK_EQ(reader.size(), truth.size());
  STEREOBS_CHECK_EQ(model.size(), truth.size());
  std::vector<size_t> present, absent;
  for (size_t i = 0; i < truth.size(); ++i) (truth[i] ? present : absent).push_back(i);
  if (present.size() < 2 || absent.size() < 2)
    throw Error("efficiency: at least 2 cases of each truth are needed");
  const double pairs = static_cast<double>(present.size() * absent.size());
  auto d_of = [&](const std::vector<double>& ratings, const std::vector<size_t>& p,
                  const std::vector<size_t>& a) {
    std::vector<double> rp, ra;
    for (size_t i : p) rp.push_back(ratings[i]);
    for (size_t i : a) ra.push_back(ratings[i]);
    return FiniteDPrime(EmpiricalAuc(rp, ra), pairs);
  };
  const double model_d = d_of(model, present, absent);
  if (!(model_d > 0))
    throw Error(
        "efficiency: the model observer does not detect the signal on these cases "
        "(AUC <= 0.5)");
  std::mt19937_64 engine(seed);
  std::vector<double> draws;
  std::vector<size_t> p(present.size()), a(absent.size());
  for (int64_t b = 0; b < resamples; ++b) {
    for (size_t& i : p) i = present[Draw(engine, present.size())];
    for (size_t& i : a) i = absent[Draw(engine, absent.size())];
    const double m = d_of(model, p, a);
    if (m > 0) draws.push_back(SignedRatio(d_of(reader, p, a), m));
  }
  if (draws.empty()) throw Error("efficiency: no resample where the model detects the signal");
  return Summarize(d_of(reader, present, absent), model_d, std::move(draws), confidence);
}

Efficiency TwoAfcEfficiency(const std::vector<double>& reader, const std::vector<double>& model,
                            double confidence, int64_t resamples, uint64_t seed) {
  STEREOBS_CHECK_EQ(reader.size(), model.size());
  const size_t n = reader.size();
  if (n < 2) throw Error("efficiency: at least 2 trials are needed");
  auto d_of = [&](const std::vector<double>& correct, const std::vector<size_t>& trials) {
    double sum = 0;
    for (size_t i : trials) sum += correct[i];
    return FiniteDPrime(sum / static_cast<double>(trials.size()),
                        static_cast<double>(trials.size()));
  };
  std::vector<size_t> all(n);
  for (size_t i = 0; i < n; ++i) all[i] = i;
  const double model_d = d_of(model, all);
  if (!(model_d > 0))
    throw Error("efficiency: the model observer is at or below chance on these trials");
  std::mt19937_64 engine(seed);
  std::vector<double> draws;
  std::vector<size_t> t(n);
  for (int64_t b = 0; b < resamples; ++b) {
    for (size_t& i : t) i = Draw(engine, n);
    const double m = d_of(model, t);
    if (m > 0) draws.push_back(SignedRatio(d_of(reader, t), m));
  }
  if (draws.empty()) throw Error("efficiency: no resample where the model is above chance");
  return Summarize(d_of(reader, all), model_d, std::move(draws), confidence);
}

double ChoAuc(const Eigen::MatrixXd& k, const Eigen::VectorXd& ds, double eps) {
  STEREOBS_CHECK(k.rows() == ds.size() && k.cols() == ds.size());
  Eigen::MatrixXd ke = k;
  ke.diagonal() *= 1 + eps;
  const Eigen::VectorXd w = ke.ldlt().solve(ds);
  const double signal = w.dot(ds);
  const double variance = w.dot(k * w) + eps * w.cwiseAbs2().dot(k.diagonal());
  if (!(variance > 0)) return 0.5;
  return Phi(signal / std::sqrt(variance) / std::sqrt(2.0));
}

InternalNoiseFit CalibrateInternalNoise(const Eigen::MatrixXd& k, const Eigen::VectorXd& ds,
                                        double target, double low, double high) {
  InternalNoiseFit fit;
  fit.auc_without_noise = ChoAuc(k, ds, 0);
  // ChoAuc falls from its value at 0 towards 1/2 as eps grows: bisection on log eps.
  auto solve = [&](double auc) {
    if (auc >= fit.auc_without_noise) return 0.0;
    if (auc <= 0.5) return kInf;
    double lo = -12, hi = 12;  // log10 eps
    if (ChoAuc(k, ds, std::pow(10.0, hi)) > auc) return kInf;
    for (int i = 0; i < 200 && hi - lo > 1e-12; ++i) {
      const double mid = 0.5 * (lo + hi);
      (ChoAuc(k, ds, std::pow(10.0, mid)) > auc ? lo : hi) = mid;
    }
    return std::pow(10.0, 0.5 * (lo + hi));
  };
  fit.eps = solve(target);
  fit.eps_low = solve(high);
  fit.eps_high = solve(low);
  fit.at_ceiling = target >= fit.auc_without_noise;
  return fit;
}

}  // namespace stereobs::stats
