#include "stereobs/display/luminance.h"

#include <algorithm>
#include <cmath>

#include "stereobs/core/check.h"

namespace stereobs::display {

double GsdfLuminance(double j) {
  STEREOBS_CHECK(j > 0);
  // PS3.14, section 7: log10 L(j) as a rational function of ln j.
  constexpr double a = -1.3011877, b = -2.5840191e-2, c = 8.0242636e-2, d = -1.0320229e-1,
                   e = 1.3646699e-1, f = 2.8745620e-2, g = -2.5468404e-2, h = -3.1978977e-3,
                   k = 1.2992634e-4, m = 1.3635334e-3;
  const double x = std::log(j);
  const double x2 = x * x, x3 = x2 * x, x4 = x3 * x, x5 = x4 * x;
  const double log10_l =
      (a + c * x + e * x2 + g * x3 + m * x4) / (1 + b * x + d * x2 + f * x3 + h * x4 + k * x5);
  return std::pow(10.0, log10_l);
}

double GsdfJnd(double luminance) {
  STEREOBS_CHECK(luminance > 0);
  // GsdfLuminance increases on [1, 5000] (checked in display_test.cpp): bisect there.
  double lo = 1, hi = 5000;
  for (int i = 0; i < 200 && hi - lo > 1e-12 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (GsdfLuminance(mid) < luminance ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

double GsdfJndPolynomial(double luminance) {
  constexpr double A = 71.498068, B = 94.593053, C = 41.912053, D = 9.8247004, E = 0.28175407,
                   F = -1.1878455, G = -0.18014349, H = 0.14710899, I = -0.017046845;
  const double x = std::log10(luminance);
  return A + x * (B + x * (C + x * (D + x * (E + x * (F + x * (G + x * (H + x * I)))))));
}

LuminanceResponse::LuminanceResponse(Kind kind, double gamma, double l_min, double l_max)
    : kind_(kind), gamma_(gamma), l_min_(l_min), l_max_(l_max) {
  STEREOBS_CHECK(l_min >= 0 && l_max > l_min);
  if (kind == Kind::kGsdf) {
    j_min_ = GsdfJnd(l_min);
    j_max_ = GsdfJnd(l_max);
  }
}

LuminanceResponse LuminanceResponse::Gamma(double gamma, double l_min, double l_max) {
  STEREOBS_CHECK(gamma > 0);
  return LuminanceResponse(Kind::kGamma, gamma, l_min, l_max);
}

LuminanceResponse LuminanceResponse::Gsdf(double l_min, double l_max) {
  return LuminanceResponse(Kind::kGsdf, 1.0, l_min, l_max);
}

LuminanceResponse LuminanceResponse::Table(std::vector<double> gray,
                                           std::vector<double> luminance) {
  STEREOBS_CHECK(gray.size() >= 2 && gray.size() == luminance.size());
  STEREOBS_CHECK(gray.front() == 0 && gray.back() == 1);
  LuminanceResponse r(Kind::kTable, 1.0, luminance.front(), luminance.back());
  r.gray_ = std::move(gray);
  r.luminance_ = std::move(luminance);
  return r;
}

double LuminanceResponse::operator()(double x) const {
  if (kind_ == Kind::kTable) {
    // The segment holding x (the end segments beyond [0, 1]).
    const auto above = std::upper_bound(gray_.begin() + 1, gray_.end() - 1, x);
    const size_t i = static_cast<size_t>(above - gray_.begin()) - 1;
    const double t = (x - gray_[i]) / (gray_[i + 1] - gray_[i]);
    return luminance_[i] + t * (luminance_[i + 1] - luminance_[i]);
  }
  if (kind_ == Kind::kGamma) {
    const double p = std::pow(std::fabs(x), gamma_);
    return l_min_ + (l_max_ - l_min_) * (x < 0 ? -p : p);
  }
  // Exactly Lmin and Lmax at the ends, whatever the bisection's last digits.
  if (x == 0) return l_min_;
  if (x == 1) return l_max_;
  return GsdfLuminance(j_min_ + x * (j_max_ - j_min_));
}

}  // namespace stereobs::display
