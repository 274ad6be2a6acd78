#include "stereobs/observer/channels.h"

#include <cmath>
#include <vector>

#include "stereobs/core/check.h"

namespace stereobs::observer {
namespace {

// Offsets of ROI pixel centres from the channel's centre, the ROI's centre moved shift_x right.
template <typename F>
Eigen::MatrixXd Tabulate(int64_t size, int64_t columns, double shift_x, F profile) {
  Eigen::MatrixXd u(size * size, columns);
  const double c = static_cast<double>(size - 1) / 2;
  for (int64_t y = 0; y < size; ++y)
    for (int64_t x = 0; x < size; ++x)
      for (int64_t j = 0; j < columns; ++j)
        u(y * size + x, j) =
            profile(static_cast<double>(x) - c - shift_x, static_cast<double>(y) - c, j);
  return u;
}

// L_j(t) by the recurrence (j + 1) L_{j+1} = (2j + 1 - t) L_j - j L_{j-1}.
double Laguerre(int64_t j, double t) {
  double l_prev = 1, l = 1 - t;
  if (j == 0) l = 1;
  for (int64_t n = 1; n < j; ++n) {
    const double next =
        ((2.0 * static_cast<double>(n) + 1 - t) * l - static_cast<double>(n) * l_prev) /
        (static_cast<double>(n) + 1);
    l_prev = l;
    l = next;
  }
  return l;
}

// The generalized L_j^(alpha)(t): (j + 1) L_{j+1} = (2j + 1 + alpha - t) L_j - (j + alpha) L_{j-1}.
double GeneralizedLaguerre(int64_t j, double alpha, double t) {
  double l_prev = 1, l = j == 0 ? 1 : 1 + alpha - t;
  for (int64_t n = 1; n < j; ++n) {
    const auto m = static_cast<double>(n);
    const double next = ((2 * m + 1 + alpha - t) * l - (m + alpha) * l_prev) / (m + 1);
    l_prev = l;
    l = next;
  }
  return l;
}

}  // namespace

Eigen::MatrixXd LaguerreGaussChannels(int64_t size, int count, double a, double shift_x) {
  STEREOBS_CHECK(count > 0 && a > 0);
  return Tabulate(size, count, shift_x, [&](double x, double y, int64_t j) {
    const double r2 = x * x + y * y, t = 2 * M_PI * r2 / (a * a);
    return std::sqrt(2.0) / a * std::exp(-M_PI * r2 / (a * a)) * Laguerre(j, t);
  });
}

Eigen::MatrixXd LaguerreGaussChannels3d(int64_t size, int count, double a) {
  STEREOBS_CHECK(count > 0 && a > 0);
  Eigen::MatrixXd u(size * size * size, count);
  const double c = static_cast<double>(size - 1) / 2;
  // In 3D the radial measure r^2 dr makes L^(1/2) the orthogonal family; the norm of channel j
  // is a^3 Gamma(j + 3/2) / (sqrt(2 pi) j!).
  std::vector<double> norm(static_cast<size_t>(count));
  for (int j = 0; j < count; ++j)
    norm[static_cast<size_t>(j)] = 1 / std::sqrt(a * a * a / std::sqrt(2 * M_PI) *
                                                 std::tgamma(j + 1.5) / std::tgamma(j + 1.0));
  for (int64_t z = 0; z < size; ++z)
    for (int64_t y = 0; y < size; ++y)
      for (int64_t x = 0; x < size; ++x) {
        const double dx = static_cast<double>(x) - c, dy = static_cast<double>(y) - c,
                     dz = static_cast<double>(z) - c;
        const double r2 = dx * dx + dy * dy + dz * dz, t = 2 * M_PI * r2 / (a * a);
        for (int64_t j = 0; j < count; ++j)
          u((z * size + y) * size + x, j) = norm[static_cast<size_t>(j)] *
                                            std::exp(-M_PI * r2 / (a * a)) *
                                            GeneralizedLaguerre(j, 0.5, t);
      }
  return u;
}

double EyeFilterResponse(double f, const EyeFilterParams& p) {
  return f <= 0 ? 0.0 : std::pow(f, p.n) * std::exp(-p.c * std::pow(f, p.g));
}

Eigen::MatrixXd EyeFilterMatrix(int64_t size, double pixels_per_degree, const EyeFilterParams& p) {
  STEREOBS_CHECK(size > 0 && pixels_per_degree > 0);
  // The kernel h(d) = (1 / N^2) sum_k E(|k| / N ppd) cos(2 pi k . d / N) over the N x N
  // frequencies k (cycles per ROI, -N/2 .. N/2 - 1 each way): E is even, so the sines cancel.
  const int64_t n = size;
  std::vector<double> cosine(static_cast<size_t>(n));
  for (int64_t m = 0; m < n; ++m)
    cosine[static_cast<size_t>(m)] =
        std::cos(2 * M_PI * static_cast<double>(m) / static_cast<double>(n));
  auto cycles = [&](int64_t k) {
    return static_cast<double>(k < (n + 1) / 2 ? k : k - n) / static_cast<double>(n);
  };
  std::vector<double> e(static_cast<size_t>(n * n));
  for (int64_t ky = 0; ky < n; ++ky)
    for (int64_t kx = 0; kx < n; ++kx)
      e[static_cast<size_t>(ky * n + kx)] =
          EyeFilterResponse(std::hypot(cycles(kx), cycles(ky)) * pixels_per_degree, p);
  std::vector<double> h(static_cast<size_t>(n * n));
  for (int64_t dy = 0; dy < n; ++dy)
    for (int64_t dx = 0; dx < n; ++dx) {
      double sum = 0;
      for (int64_t ky = 0; ky < n; ++ky)
        for (int64_t kx = 0; kx < n; ++kx)
          sum += e[static_cast<size_t>(ky * n + kx)] *
                 cosine[static_cast<size_t>((kx * dx + ky * dy) % n)];
      h[static_cast<size_t>(dy * n + dx)] = sum / static_cast<double>(n * n);
    }
  Eigen::MatrixXd m(n * n, n * n);
  for (int64_t py = 0; py < n; ++py)
    for (int64_t px = 0; px < n; ++px)
      for (int64_t qy = 0; qy < n; ++qy)
        for (int64_t qx = 0; qx < n; ++qx)
          m(py * n + px, qy * n + qx) =
              h[static_cast<size_t>(((py - qy + n) % n) * n + (px - qx + n) % n)];
  return m;
}

Eigen::MatrixXd GaborChannels(int64_t size, const std::vector<double>& frequencies,
                              const std::vector<double>& orientations, double width_factor,
                              double shift_x) {
  STEREOBS_CHECK(!frequencies.empty() && !orientations.empty());
  const int64_t per_f = static_cast<int64_t>(orientations.size()) * 2;
  return Tabulate(size, static_cast<int64_t>(frequencies.size()) * per_f, shift_x,
                  [&](double x, double y, int64_t j) {
                    const double f = frequencies[static_cast<size_t>(j / per_f)];
                    const double t = orientations[static_cast<size_t>((j % per_f) / 2)];
                    const double phase = static_cast<double>(j % 2) * M_PI / 2;
                    const double w = width_factor / f;
                    return std::exp(-4 * std::log(2.0) * (x * x + y * y) / (w * w)) *
                           std::cos(2 * M_PI * f * (x * std::cos(t) + y * std::sin(t)) + phase);
                  });
}

Eigen::MatrixXd DogChannels(int64_t size, int count, double sigma0, double alpha, double q,
                            double shift_x) {
  STEREOBS_CHECK(count > 0 && sigma0 > 0 && alpha > 1 && q > 1);
  return Tabulate(size, count, shift_x, [&](double x, double y, int64_t j) {
    const double s = sigma0 * std::pow(alpha, static_cast<double>(j)), r2 = x * x + y * y;
    return std::exp(-r2 / (2 * q * q * s * s)) - std::exp(-r2 / (2 * s * s));
  });
}

}  // namespace stereobs::observer
