// Gray level to luminance: a gamma curve, or the DICOM PS3.14 Grayscale Standard Display
// Function (GSDF) calibrated between a display's Lmin and Lmax.
//
//   const LuminanceResponse gsdf = LuminanceResponse::Gsdf(0.5, 350);
//   double l = gsdf(0.5);   // cd/m^2 at half drive: the middle JND index between Lmin and Lmax
#pragma once

#include <vector>

namespace stereobs::display {

// The GSDF: luminance in cd/m^2 of JND index j (PS3.14 eq 1; defined for 1 <= j <= 1023,
// 0.05 to 3993 cd/m^2; the formula is used as it is above that range, up to j = 5000).
double GsdfLuminance(double j);
// Its exact inverse for 0.05 <= l, by bisection on GsdfLuminance (monotone for j >= 1).
double GsdfJnd(double luminance);
// The standard's own polynomial approximation of the inverse (PS3.14 eq 2), within about 0.5
// JND of GsdfJnd.
double GsdfJndPolynomial(double luminance);

// x in [0, 1] (the display's normalized gray level, x = G / (2^bits - 1)) to luminance. Values
// outside [0, 1] are not clipped: the formula is extended (clipping is the gray-range step's job).
class LuminanceResponse {
 public:
  // L = Lmin + (Lmax - Lmin) x^gamma; x < 0 maps through -|x|^gamma.
  static LuminanceResponse Gamma(double gamma, double l_min, double l_max);
  // Equal steps of x are equal steps of JND index between j(Lmin) and j(Lmax).
  static LuminanceResponse Gsdf(double l_min, double l_max);
  // A measured response: luminance[i] cd/m^2 at gray[i], linear between the points and beyond
  // the ends along the end segments. gray rises from 0 to 1, luminance rises (checked by the
  // profile reader, display/profile.h).
  static LuminanceResponse Table(std::vector<double> gray, std::vector<double> luminance);

  double operator()(double x) const;
  double black() const { return l_min_; }  // L(0)
  double white() const { return l_max_; }  // L(1)

 private:
  enum class Kind { kGamma, kGsdf, kTable };
  LuminanceResponse(Kind kind, double gamma, double l_min, double l_max);
  Kind kind_;
  double gamma_, l_min_, l_max_, j_min_ = 0, j_max_ = 0;
  std::vector<double> gray_, luminance_;  // kTable
};

}  // namespace stereobs::display
