#include "stereobs/object/volume.h"

#include <algorithm>
#include <array>
#include <vector>

#include "stereobs/core/parallel.h"
#include "stereobs/object/image_key.h"

namespace stereobs::object {

std::string_view HypothesisName(Hypothesis h) {
  return h == Hypothesis::kPresent ? "present" : "absent";
}

Extent3 ExtentOf(const Volume& volume) {
  return std::visit([](const auto& g) { return g.extent(); }, volume);
}

std::string_view VoxelTypeName(VoxelType type) {
  return type == VoxelType::kUint8 ? "uint8" : "float32";
}

namespace {

VolumeStats StatsOfGray(const Grid3<uint8_t>& g) {
  // A histogram is exact and order-free.
  const int64_t nz = g.extent().nz, per_slice = g.extent().nx * g.extent().ny;
  std::vector<std::array<int64_t, 256>> slices(static_cast<size_t>(nz));
  ParallelFor(0, nz, [&](int64_t k) {
    auto& h = slices[static_cast<size_t>(k)];
    h.fill(0);
    const uint8_t* v = g.Slice(k);
    for (int64_t n = 0; n < per_slice; ++n) ++h[v[n]];
  });
  std::array<int64_t, 256> histogram{};
  for (const auto& h : slices)
    for (int b = 0; b < 256; ++b) histogram[b] += h[b];
  VolumeStats s;
  s.count = g.size();
  if (s.count == 0) return s;
  double sum = 0;
  for (int b = 0; b < 256; ++b) sum += static_cast<double>(histogram[b]) * b;
  s.mean = sum / static_cast<double>(s.count);
  double m2 = 0;
  for (int b = 0; b < 256; ++b)
    m2 += static_cast<double>(histogram[b]) * (b - s.mean) * (b - s.mean);
  s.variance = m2 / static_cast<double>(s.count);
  int lo = 0, hi = 255;
  while (histogram[lo] == 0) ++lo;
  while (histogram[hi] == 0) --hi;
  s.min = lo;
  s.max = hi;
  return s;
}

VolumeStats StatsOfFloat(const Grid3<float>& g) {
  struct Partial {
    double n = 0, mean = 0, m2 = 0, min = 0, max = 0;
  };
  const int64_t nz = g.extent().nz, per_slice = g.extent().nx * g.extent().ny;
  std::vector<Partial> slices(static_cast<size_t>(nz));
  ParallelFor(0, nz, [&](int64_t k) {
    const float* v = g.Slice(k);
    Partial p;
    p.n = static_cast<double>(per_slice);
    if (per_slice == 0) return;
    double sum = 0;
    p.min = p.max = v[0];
    for (int64_t n = 0; n < per_slice; ++n) {
      sum += v[n];
      p.min = std::min<double>(p.min, v[n]);
      p.max = std::max<double>(p.max, v[n]);
    }
    p.mean = sum / p.n;
    for (int64_t n = 0; n < per_slice; ++n) p.m2 += (v[n] - p.mean) * (v[n] - p.mean);
    slices[static_cast<size_t>(k)] = p;
  });
  // Chan et al.'s pairwise merge, slice by slice in order.
  Partial total;
  bool first = true;
  for (const Partial& p : slices) {
    if (p.n == 0) continue;
    if (first) {
      total = p;
      first = false;
      continue;
    }
    const double n = total.n + p.n, delta = p.mean - total.mean;
    total.mean += delta * p.n / n;
    total.m2 += p.m2 + delta * delta * total.n * p.n / n;
    total.n = n;
    total.min = std::min(total.min, p.min);
    total.max = std::max(total.max, p.max);
  }
  VolumeStats s;
  s.count = g.size();
  if (s.count == 0) return s;
  s.mean = total.mean;
  s.variance = total.m2 / total.n;
  s.min = total.min;
  s.max = total.max;
  return s;
}

}  // namespace

VolumeStats ComputeStats(const Volume& volume) {
  if (const auto* g = std::get_if<Grid3<uint8_t>>(&volume)) return StatsOfGray(*g);
  return StatsOfFloat(std::get<Grid3<float>>(volume));
}

}  // namespace stereobs::object
