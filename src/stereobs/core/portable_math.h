// Elementary functions that give the same bits on every IEEE-754 machine and compiler.
//
// libm's exp and log may differ in the last bit between library versions, and a compiler may
// fuse a*b+c into an FMA; either would change which gray level a voxel rounds to. These use
// only +, -, *, /, sqrt, frexp and ldexp, which IEEE-754 defines exactly, and the project is
// built with -ffp-contract=off. Accuracy is within a few units in the last place.
#pragma once

#include <cstddef>

namespace stereobs {

// Natural logarithm, x > 0 and finite.
double PortableLog(double x);

// e^x; returns 0 below -745 and +inf above 709.78.
double PortableExp(double x);

// The standard normal quantile Phi^-1(p) for 0 < p < 1 (Wichura 1988, algorithm AS 241,
// PPND16: relative error about 1e-16). Rounding in its rational functions can make it step back
// by a few units in the last place between neighbouring p; WhiteNoise's gray-level table is
// exact regardless (see white_noise_test.cpp).
double NormalQuantile(double p);

// z[i] = NormalQuantile(p[i]) for i < n, bit for bit, in SIMD lanes (normal_quantiles.cpp).
void NormalQuantiles(const double* p, size_t n, double* z);

}  // namespace stereobs
