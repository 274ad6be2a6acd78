// Channels for the channelized Hotelling observer: each column of the returned matrix is one
// channel's profile over a size x size region of interest (row by row, centred on the ROI's
// centre), so channel outputs are v = U^T roi.
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <vector>

namespace stereobs::observer {

// Laguerre-Gauss: u_j(r) = (sqrt(2) / a) exp(-pi r^2 / a^2) L_j(2 pi r^2 / a^2), j < count.
Eigen::MatrixXd LaguerreGaussChannels(int64_t size, int count, double width);

// Gabor: exp(-4 ln 2 r^2 / w_f^2) cos(2 pi f (x cos t + y sin t) + phase) for each frequency f
// (cycles per pixel; channel width w = width_factor / f), orientation t (radians)
// and the phases 0 and pi/2.
Eigen::MatrixXd GaborChannels(int64_t size, const std::vector<double>& frequencies,
                              const std::vector<double>& orientations, double width_factor);

// Dense difference of Gaussians: exp(-r^2 / (2 (Q s_j)^2)) - exp(-r^2 / (2 s_j^2)),
// s_j = s0 alpha^j (Abbey & Barrett 2001).
Eigen::MatrixXd DogChannels(int64_t size, int count, double sigma0, double alpha, double q);

}  // namespace stereobs::observer
