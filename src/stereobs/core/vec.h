// Small math: 3-vectors and 4x4 matrices in double precision.
//
// Matrices follow Direct3D's row-vector convention, as the paper's projection matrix (eq 11-12)
// does: a point p maps to p' = [p 1] M.
#pragma once

#include <array>
#include <cmath>

namespace stereobs {

struct Vec3 {
  double x = 0, y = 0, z = 0;

  Vec3 operator+(const Vec3& b) const { return {x + b.x, y + b.y, z + b.z}; }
  Vec3 operator-(const Vec3& b) const { return {x - b.x, y - b.y, z - b.z}; }
  Vec3 operator*(double s) const { return {x * s, y * s, z * s}; }
  double operator[](int i) const { return i == 0 ? x : i == 1 ? y : z; }
  bool operator==(const Vec3&) const = default;
};

inline double Dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline double Length(const Vec3& a) { return std::sqrt(Dot(a, a)); }

struct Mat4 {
  std::array<std::array<double, 4>, 4> m{};

  // [x y z w] M.
  std::array<double, 4> Transform(const std::array<double, 4>& v) const {
    std::array<double, 4> r{};
    for (int c = 0; c < 4; ++c)
      r[c] = v[0] * m[0][c] + v[1] * m[1][c] + v[2] * m[2][c] + v[3] * m[3][c];
    return r;
  }
};

inline double Radians(double degrees) { return degrees * (3.14159265358979323846 / 180.0); }
inline double Degrees(double radians) { return radians * (180.0 / 3.14159265358979323846); }

}  // namespace stereobs
