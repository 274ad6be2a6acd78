#include "stereobs/observer/channels.h"

#include <cmath>

#include "stereobs/core/check.h"

namespace stereobs::observer {
namespace {

// Offsets of ROI pixel centres from the ROI's centre.
template <typename F>
Eigen::MatrixXd Tabulate(int64_t size, int64_t columns, F profile) {
  Eigen::MatrixXd u(size * size, columns);
  const double c = static_cast<double>(size - 1) / 2;
  for (int64_t y = 0; y < size; ++y)
    for (int64_t x = 0; x < size; ++x)
      for (int64_t j = 0; j < columns; ++j)
        u(y * size + x, j) = profile(static_cast<double>(x) - c, static_cast<double>(y) - c, j);
  return u;
}

}  // namespace

Eigen::MatrixXd LaguerreGaussChannels(int64_t size, int count, double a) {
  STEREOBS_CHECK(count > 0 && a > 0);
  return Tabulate(size, count, [&](double x, double y, int64_t j) {
    const double r2 = x * x + y * y, t = 2 * M_PI * r2 / (a * a);
    // L_j by the recurrence (j + 1) L_{j+1} = (2j + 1 - t) L_j - j L_{j-1}.
    double l_prev = 1, l = 1 - t;
    if (j == 0) l = 1;
    for (int64_t n = 1; n < j; ++n) {
      const double next =
          ((2.0 * static_cast<double>(n) + 1 - t) * l - static_cast<double>(n) * l_prev) /
          (static_cast<double>(n) + 1);
      l_prev = l;
      l = next;
    }
    return std::sqrt(2.0) / a * std::exp(-M_PI * r2 / (a * a)) * l;
  });
}

Eigen::MatrixXd GaborChannels(int64_t size, const std::vector<double>& frequencies,
                              const std::vector<double>& orientations, double width_factor) {
  STEREOBS_CHECK(!frequencies.empty() && !orientations.empty());
  const int64_t per_f = static_cast<int64_t>(orientations.size()) * 2;
  return Tabulate(size, static_cast<int64_t>(frequencies.size()) * per_f,
                  [&](double x, double y, int64_t j) {
                    const double f = frequencies[static_cast<size_t>(j / per_f)];
                    const double t = orientations[static_cast<size_t>((j % per_f) / 2)];
                    const double phase = static_cast<double>(j % 2) * M_PI / 2;
                    const double w = width_factor / f;
                    return std::exp(-4 * std::log(2.0) * (x * x + y * y) / (w * w)) *
                           std::cos(2 * M_PI * f * (x * std::cos(t) + y * std::sin(t)) + phase);
                  });
}

Eigen::MatrixXd DogChannels(int64_t size, int count, double sigma0, double alpha, double q) {
  STEREOBS_CHECK(count > 0 && sigma0 > 0 && alpha > 1 && q > 1);
  return Tabulate(size, count, [&](double x, double y, int64_t j) {
    const double s = sigma0 * std::pow(alpha, static_cast<double>(j)), r2 = x * x + y * y;
    return std::exp(-r2 / (2 * q * q * s * s)) - std::exp(-r2 / (2 * s * s));
  });
}

}  // namespace stereobs::observer
