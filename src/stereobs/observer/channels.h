// Channels for the channelized Hotelling observer: each column of the returned matrix is one
// channel's profile over a size x size region of interest (row by row, centred on the ROI's
// centre), so channel outputs are v = U^T roi.
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <vector>

namespace stereobs::observer {

// Every channel function takes shift_x: the channels centred shift_x pixels right of the ROI's
// centre (the binocular CHO's disparities).

// Laguerre-Gauss: u_j(r) = (sqrt(2) / a) exp(-pi r^2 / a^2) L_j(2 pi r^2 / a^2), j < count.
Eigen::MatrixXd LaguerreGaussChannels(int64_t size, int count, double width, double shift_x = 0);

// 3D Laguerre-Gauss on a size^3 cube (x fastest, z slowest), centred on the cube's centre:
// u_j(r) = N_j exp(-pi r^2 / a^2) L_j^(1/2)(2 pi r^2 / a^2), r the 3D radius: the generalized
// Laguerre polynomials make them orthonormal in 3D (N_0 = 2^(3/4) / a^(3/2)).
Eigen::MatrixXd LaguerreGaussChannels3d(int64_t size, int count, double width);

// The eye filter of the NPWE observer, E(f) = f^n exp(-c f^g), f in cycles per degree
// (Burgess 1994; n = 1.3, c = 0.04, g = 2 peak at 4 cycles per degree).
struct EyeFilterParams {
  double n = 1.3, c = 0.04, g = 2;
};
double EyeFilterResponse(double cycles_per_degree, const EyeFilterParams& params);
// E as a circular convolution of a size x size ROI (size^2 x size^2, symmetric): frequency k
// cycles per ROI is k / size cycles per pixel, times pixels_per_degree cycles per degree.
Eigen::MatrixXd EyeFilterMatrix(int64_t size, double pixels_per_degree,
                                const EyeFilterParams& params);

// Gabor: exp(-4 ln 2 r^2 / w_f^2) cos(2 pi f (x cos t + y sin t) + phase) for each frequency f
// (cycles per pixel; channel width w = width_factor / f), orientation t (radians)
// and the phases 0 and pi/2.
Eigen::MatrixXd GaborChannels(int64_t size, const std::vector<double>& frequencies,
                              const std::vector<double>& orientations, double width_factor,
                              double shift_x = 0);

// Dense difference of Gaussians: exp(-r^2 / (2 (Q s_j)^2)) - exp(-r^2 / (2 s_j^2)),
// s_j = s0 alpha^j (Abbey & Barrett 2001).
Eigen::MatrixXd DogChannels(int64_t size, int count, double sigma0, double alpha, double q,
                            double shift_x = 0);

}  // namespace stereobs::observer
