#include "stereobs/object/backgrounds.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "stereobs/core/check.h"
#include "stereobs/core/parallel.h"
#include "stereobs/core/portable_math.h"
#include "stereobs/object/volume.h"

namespace stereobs::object {

// ---------------------------------------------------------------------------------------------
// White noise

WhiteNoise::WhiteNoise(double mean, double stddev, uint64_t seed, RandomEngine engine)
    : mean_(mean), stddev_(stddev), seed_(seed), engine_(engine) {
  STEREOBS_CHECK(stddev >= 0.0);
  // Smallest word reaching each gray level, by bisection on the very function the general
  // path evaluates; ValueFromWord is monotone in w.
  constexpr uint64_t kWords = uint64_t{1} << 32;
  thresholds_[0] = 0;
  thresholds_[256] = kWords;
  for (int g = 1; g < 256; ++g) {
    uint64_t lo = 0, hi = kWords;  // answer in [lo, hi]
    while (lo < hi) {
      const uint64_t mid = lo + (hi - lo) / 2;
      if (QuantizeGray(ValueFromWord(static_cast<uint32_t>(mid))) >= g)
        hi = mid;
      else
        lo = mid + 1;
    }
    thresholds_[g] = lo;
  }
  guide_.resize(size_t{1} << (32 - kGuideShift));
  for (size_t cell = 0; cell < guide_.size(); ++cell)
    guide_[cell] = QuantizeGray(ValueFromWord(static_cast<uint32_t>(cell << kGuideShift)));
}

RandomStream WhiteNoise::StreamFor(const ImageKey& key) const {
  return RandomStream{seed_, Stream::kBackgroundVoxels, static_cast<uint32_t>(key.hypothesis),
                      key.index};
}

double WhiteNoise::ValueFromWord(uint32_t w) const {
  return mean_ + stddev_ * NormalQuantile(UniformFromWord(w));
}

void WhiteNoise::Generate(const ImageKey& key, Grid3<double>& field,
                          ProgressReporter* progress) const {
  if (engine_ == RandomEngine::kMt19937) {
    // Sequential by nature: one generator per image, seeded from (seed, hypothesis, index).
    std::seed_seq seq{static_cast<uint32_t>(seed_), static_cast<uint32_t>(seed_ >> 32),
                      static_cast<uint32_t>(key.hypothesis), key.index};
    std::mt19937 rng(seq);
    std::normal_distribution<double> normal(mean_, stddev_);
    for (int64_t n = 0; n < field.size(); ++n) field[n] = normal(rng);
    if (progress) progress->Add(field.extent().nz);
    return;
  }
  const RandomStream stream = StreamFor(key);
  const Extent3 e = field.extent();
  const int64_t per_slice = e.nx * e.ny;
  ParallelFor(0, e.nz, [&](int64_t k) {
    double* out = field.Slice(k);
    const int64_t first = k * per_slice;
    for (int64_t n = 0; n < per_slice; ++n)
      out[n] = ValueFromWord(stream.WordAt(static_cast<uint64_t>(first + n)));
    if (progress) progress->Add(1);
  });
}

// ---------------------------------------------------------------------------------------------
// Lumpy

LumpyBackground::LumpyBackground(const LumpyParams& params, uint64_t seed)
    : params_(params), seed_(seed) {
  STEREOBS_CHECK(params.width > 0.0 && params.mean_count >= 0.0);
}

std::vector<LumpyBackground::Lump> LumpyBackground::DrawLumps(const ImageKey& key,
                                                              const Extent3& e) const {
  CounterRng rng(
      RandomStream{seed_, Stream::kLumps, static_cast<uint32_t>(key.hypothesis), key.index});
  const uint64_t count = rng.Poisson(params_.mean_count);
  std::vector<Lump> lumps(count);
  // Uniform over the volume's box, [-1/2, n - 1/2) in voxel coordinates.
  for (Lump& l : lumps) {
    l.x = rng.Uniform() * static_cast<double>(e.nx) - 0.5;
    l.y = rng.Uniform() * static_cast<double>(e.ny) - 0.5;
    l.z = rng.Uniform() * static_cast<double>(e.nz) - 0.5;
  }
  return lumps;
}

namespace {

// The voxel indices within `radius` of `centre` along an axis of n voxels: [lo, hi].
struct IndexRange {
  int64_t lo, hi;
  bool empty() const { return hi < lo; }
};
IndexRange RangeAround(double centre, double radius, int64_t n) {
  return {std::max<int64_t>(0, static_cast<int64_t>(std::ceil(centre - radius))),
          std::min<int64_t>(n - 1, static_cast<int64_t>(std::floor(centre + radius)))};
}

}  // namespace

void LumpyBackground::Generate(const ImageKey& key, Grid3<double>& field,
                               ProgressReporter* progress) const {
  const Extent3 e = field.extent();
  const std::vector<Lump> lumps = DrawLumps(key, e);
  const double s = params_.width, radius = kCutoffWidths * s;
  const double inv_two_s2 = 1.0 / (2.0 * s * s);
  // Separable: exp(-|d|^2/2s^2) = gx gy gz, each factor tabulated once per lump and axis.
  struct Factors {
    IndexRange x, y, z;
    std::vector<double> gx, gy, gz;
  };
  std::vector<Factors> factors(lumps.size());
  auto tabulate = [&](double c, int64_t n, IndexRange& range, std::vector<double>& g) {
    range = RangeAround(c, radius, n);
    for (int64_t i = range.lo; i <= range.hi; ++i) {
      const double d = static_cast<double>(i) - c;
      g.push_back(PortableExp(-d * d * inv_two_s2));
    }
  };
  ParallelFor(0, static_cast<int64_t>(lumps.size()), [&](int64_t n) {
    const Lump& l = lumps[static_cast<size_t>(n)];
    Factors& f = factors[static_cast<size_t>(n)];
    tabulate(l.x, e.nx, f.x, f.gx);
    tabulate(l.y, e.ny, f.y, f.gy);
    tabulate(l.z, e.nz, f.z, f.gz);
  });
  // One task per slice adds the lumps in their drawn order: the same sums on any thread count.
  ParallelFor(0, e.nz, [&](int64_t k) {
    double* slice = field.Slice(k);
    std::fill(slice, slice + e.nx * e.ny, params_.dc);
    for (const Factors& f : factors) {
      if (k < f.z.lo || k > f.z.hi || f.x.empty() || f.y.empty()) continue;
      const double az = params_.amplitude * f.gz[static_cast<size_t>(k - f.z.lo)];
      for (int64_t j = f.y.lo; j <= f.y.hi; ++j) {
        const double azy = az * f.gy[static_cast<size_t>(j - f.y.lo)];
        double* row = slice + j * e.nx;
        for (int64_t i = f.x.lo; i <= f.x.hi; ++i)
          row[i] += azy * f.gx[static_cast<size_t>(i - f.x.lo)];
      }
    }
    if (progress) progress->Add(1);
  });
}

// ---------------------------------------------------------------------------------------------
// Clustered lumpy

ClusteredLumpyBackground::ClusteredLumpyBackground(const ClusteredLumpyParams& params,
                                                   uint64_t seed)
    : params_(params), seed_(seed) {
  STEREOBS_CHECK(params.cutoff_radius > 0.0);
}

std::vector<ClusteredLumpyBackground::Blob> ClusteredLumpyBackground::DrawBlobs(
    const ImageKey& key, const Extent3& e) const {
  CounterRng rng(
      RandomStream{seed_, Stream::kClusters, static_cast<uint32_t>(key.hypothesis), key.index});
  std::vector<Blob> blobs;
  const uint64_t clusters = rng.Poisson(params_.cluster_count);
  for (uint64_t c = 0; c < clusters; ++c) {
    const double cx = rng.Uniform() * static_cast<double>(e.nx) - 0.5;
    const double cy = rng.Uniform() * static_cast<double>(e.ny) - 0.5;
    const double cz = rng.Uniform() * static_cast<double>(e.nz) - 0.5;
    const uint64_t n = rng.Poisson(params_.blobs_per_cluster);
    for (uint64_t b = 0; b < n; ++b) {
      Blob blob;
      const double sigma = params_.cluster_spread;
      blob.centre = {cx + sigma * rng.Normal(), cy + sigma * rng.Normal(),
                     cz + sigma * rng.Normal()};
      // A uniformly random rotation: a normalized 4D Gaussian vector is a uniform unit
      // quaternion.
      double w = rng.Normal(), x = rng.Normal(), y = rng.Normal(), z = rng.Normal();
      const double norm = std::sqrt(w * w + x * x + y * y + z * z);
      w /= norm, x /= norm, y /= norm, z /= norm;
      blob.rotation = {1 - 2 * (y * y + z * z), 2 * (x * y - w * z),     2 * (x * z + w * y),
                       2 * (x * y + w * z),     1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
                       2 * (x * z - w * y),     2 * (y * z + w * x),     1 - 2 * (x * x + y * y)};
      blobs.push_back(blob);
    }
  }
  return blobs;
}

double ClusteredLumpyBackground::BlobProfile(double dx, double dy, double dz) const {
  const double rho2 = dx * dx + dy * dy + dz * dz;
  if (rho2 == 0.0) return 1.0;
  const double rho = std::sqrt(rho2);
  if (rho > params_.cutoff_radius) return 0.0;
  const auto& L = params_.blob_length;
  // L(r) = rho / sqrt(t) with t = sum (d_i / L_i)^2, so alpha rho^beta / L = alpha rho^(beta-1)
  // sqrt(t).
  const double t =
      (dx / L[0]) * (dx / L[0]) + (dy / L[1]) * (dy / L[1]) + (dz / L[2]) * (dz / L[2]);
  return std::exp(-params_.alpha * std::pow(rho, params_.beta - 1.0) * std::sqrt(t));
}

void ClusteredLumpyBackground::Generate(const ImageKey& key, Grid3<double>& field,
                                        ProgressReporter* progress) const {
  const Extent3 e = field.extent();
  const std::vector<Blob> blobs = DrawBlobs(key, e);
  const double radius = params_.cutoff_radius;
  ParallelFor(0, e.nz, [&](int64_t k) {
    double* slice = field.Slice(k);
    std::fill(slice, slice + e.nx * e.ny, params_.dc);
    for (const Blob& b : blobs) {
      const double dz = static_cast<double>(k) - b.centre[2];
      if (std::fabs(dz) > radius) continue;
      const double r_xy = std::sqrt(radius * radius - dz * dz);
      const IndexRange ys = RangeAround(b.centre[1], r_xy, e.ny);
      const IndexRange xs = RangeAround(b.centre[0], r_xy, e.nx);
      const auto& R = b.rotation;
      for (int64_t j = ys.lo; j <= ys.hi; ++j) {
        const double dy = static_cast<double>(j) - b.centre[1];
        double* row = slice + j * e.nx;
        for (int64_t i = xs.lo; i <= xs.hi; ++i) {
          const double dx = static_cast<double>(i) - b.centre[0];
          // Offset in the blob's axes: R^T d.
          const double u = R[0] * dx + R[3] * dy + R[6] * dz;
          const double v = R[1] * dx + R[4] * dy + R[7] * dz;
          const double w = R[2] * dx + R[5] * dy + R[8] * dz;
          row[i] += params_.amplitude * BlobProfile(u, v, w);
        }
      }
    }
    if (progress) progress->Add(1);
  });
}

// ---------------------------------------------------------------------------------------------
// From a file

FileBackground::FileBackground(Grid3<double> volume, std::string path)
    : volume_(std::move(volume)), path_(std::move(path)) {}

void FileBackground::Generate(const ImageKey&, Grid3<double>& field,
                              ProgressReporter* progress) const {
  STEREOBS_CHECK(field.extent() == volume_.extent());
  std::copy(volume_.data(), volume_.data() + volume_.size(), field.data());
  if (progress) progress->Add(field.extent().nz);
}

}  // namespace stereobs::object
