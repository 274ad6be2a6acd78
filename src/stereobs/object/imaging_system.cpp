#include "stereobs/object/imaging_system.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "stereobs/core/parallel.h"
#include "stereobs/core/portable_math.h"
#include "stereobs/core/random.h"

namespace stereobs::object {

void GaussianBlur(Grid3<double>& field, double sigma) {
  if (sigma <= 0) return;
  const int64_t radius = static_cast<int64_t>(std::ceil(4.0 * sigma));
  std::vector<double> kernel(static_cast<size_t>(2 * radius + 1));
  double sum = 0;
  for (int64_t t = -radius; t <= radius; ++t) {
    const double w = PortableExp(-static_cast<double>(t * t) / (2.0 * sigma * sigma));
    kernel[static_cast<size_t>(t + radius)] = w;
    sum += w;
  }
  for (double& w : kernel) w /= sum;

  const Extent3 e = field.extent();
  const std::array<int64_t, 3> n = {e.nx, e.ny, e.nz};
  const std::array<int64_t, 3> stride = {1, e.nx, e.nx * e.ny};
  for (int axis = 0; axis < 3; ++axis) {
    const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
    const int64_t len = n[axis];
    // One task per line along `axis`; each line is read into a buffer, then written back.
    ParallelFor(0, n[a1] * n[a2], [&](int64_t line) {
      const int64_t base = (line % n[a1]) * stride[a1] + (line / n[a1]) * stride[a2];
      std::vector<double> in(static_cast<size_t>(len));
      for (int64_t t = 0; t < len; ++t) in[static_cast<size_t>(t)] = field[base + t * stride[axis]];
      for (int64_t t = 0; t < len; ++t) {
        double acc = 0;
        for (int64_t d = -radius; d <= radius; ++d) {
          const int64_t s = std::clamp<int64_t>(t + d, 0, len - 1);
          acc += kernel[static_cast<size_t>(d + radius)] * in[static_cast<size_t>(s)];
        }
        field[base + t * stride[axis]] = acc;
      }
    });
  }
}

void ImagingSystem::Apply(uint64_t seed, const ImageKey& key, Grid3<double>& field) const {
  GaussianBlur(field, blur_sigma);
  AddNoise(seed, key, field);
}

void ImagingSystem::AddNoise(uint64_t seed, const ImageKey& key, Grid3<double>& region) const {
  if (!(noise_stddev > 0)) return;
  ParallelFor(0, region.extent().nz, [&](int64_t k) { AddNoiseToSlice(seed, key, region, k); });
}

void ImagingSystem::AddNoiseToSlice(uint64_t seed, const ImageKey& key, Grid3<double>& region,
                                    int64_t k) const {
  AddNoiseToSlice(seed, key, region.origin(), region.extent(), region.whole_extent(), k,
                  region.Slice(k));
}

void ImagingSystem::AddNoiseToSlice(uint64_t seed, const ImageKey& key,
                                    const std::array<int64_t, 3>& o, const Extent3& e,
                                    const Extent3& whole, int64_t k, double* slice) const {
  if (!(noise_stddev > 0)) return;
  const RandomStream stream{seed, Stream::kImagingNoise, static_cast<uint32_t>(key.hypothesis),
                            key.index};
  // Draw n is words 2n and 2n + 1 (RandomStream::NormalAt): the rows' draws from their blocks,
  // several rows' blocks computed together (WordsOfRuns, the vector lanes full); then the
  // slice's quantiles together, in SIMD lanes (NormalQuantile's bits).
  constexpr uint64_t kBatchBlocks = 512;  // 8 KiB of words
  const auto per_slice = static_cast<size_t>(e.nx * e.ny);
  std::vector<double> p(per_slice), z(per_slice);
  const auto rows = static_cast<size_t>(e.ny);
  std::vector<uint64_t> draw0(rows), firsts(rows), counts(rows);
  for (size_t j = 0; j < rows; ++j) {
    draw0[j] = static_cast<uint64_t>(
        o[0] + whole.nx * (o[1] + static_cast<int64_t>(j) + whole.ny * (o[2] + k)));
    firsts[j] = draw0[j] / 2;
    counts[j] = (draw0[j] + static_cast<uint64_t>(e.nx) + 1) / 2 - firsts[j];
  }
  std::vector<uint32_t> words;
  for (size_t j0 = 0; j0 < rows;) {
    // Rows [j0, j1): at least one, then as many as the batch holds.
    size_t j1 = j0;
    uint64_t blocks = 0;
    do {
      blocks += counts[j1++];
    } while (j1 < rows && blocks + counts[j1] <= kBatchBlocks);
    words.resize(4 * blocks);
    stream.WordsOfRuns(firsts.data() + j0, counts.data() + j0, j1 - j0, words.data());
    const uint32_t* run = words.data();
    for (size_t j = j0; j < j1; ++j) {
      const uint32_t* w = run + 2 * (draw0[j] - 2 * firsts[j]);
      double* row_p = p.data() + j * static_cast<size_t>(e.nx);
      UniformsFromWordPairs(w, static_cast<size_t>(e.nx), row_p);
      run += 4 * counts[j];
    }
    j0 = j1;
  }
  NormalQuantiles(p.data(), per_slice, z.data());
  for (size_t n = 0; n < per_slice; ++n) slice[n] += noise_stddev * z[n];
}

}  // namespace stereobs::object
