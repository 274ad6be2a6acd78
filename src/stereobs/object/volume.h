// The data g: a volume of 8-bit gray levels (the default, as a GPU texture would hold them) or of
// float voxels, with summary statistics.
#pragma once

#include <cstdint>
#include <string_view>
#include <variant>

#include "stereobs/core/grid.h"

namespace stereobs::object {

enum class VoxelType { kUint8, kFloat32 };

using Volume = std::variant<Grid3<uint8_t>, Grid3<float>>;

Extent3 ExtentOf(const Volume& volume);
std::string_view VoxelTypeName(VoxelType type);  // "uint8", "float32"

// The gray level a real value becomes: clipped to [0, 255], then rounded to nearest with halves
// rounded up (floor(x + 0.5)), as a conversion to an 8-bit texture does.
inline uint8_t QuantizeGray(double x) {
  if (!(x > 0.0)) return 0;  // also NaN
  if (x >= 255.0) return 255;
  return static_cast<uint8_t>(static_cast<int>(x + 0.5));
}

// out[v] = QuantizeGray(in[v]) for v < n, in SIMD lanes (quantize.cpp); returns how many in[v] lie
// below 0 or above 255.
int64_t QuantizeGrayRow(const double* in, int64_t n, uint8_t* out);

// Population statistics of all voxels (variance divides by the count). Computed in a fixed
// order, so the same volume gives the same bits on any thread count.
struct VolumeStats {
  int64_t count = 0;
  double mean = 0, variance = 0, min = 0, max = 0;
};
VolumeStats ComputeStats(const Volume& volume);

}  // namespace stereobs::object
