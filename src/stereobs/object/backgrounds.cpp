#include "stereobs/object/backgrounds.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>

#include "stereobs/core/check.h"
#include "stereobs/core/parallel.h"
#include "stereobs/core/portable_math.h"
#include "stereobs/object/volume.h"

namespace stereobs::object {

void Background::GenerateRegion(const ImageKey& key, const Extent3& whole, const VoxelBox& box,
                                Grid3<double>& region) const {
  Grid3<double> field(whole);
  Generate(key, field);
  region = Crop(field, box);
}

namespace {

// A region generated whole, read slice by slice.
class WholeRegionSlices final : public Background::RegionSlices {
 public:
  WholeRegionSlices(Grid3<double> region, int64_t k0) : region_(std::move(region)), k0_(k0) {}
  void Slice(int64_t k, double* out) const override {
    const double* in = region_.Slice(k - k0_);
    std::copy(in, in + region_.extent().nx * region_.extent().ny, out);
  }

 private:
  Grid3<double> region_;
  int64_t k0_;
};

// Every slice of `box` from `slices` into `region` (the box's extent), one task per slice.
void FillRegion(const Background::RegionSlices& slices, const VoxelBox& box, Grid3<double>& region,
                ProgressReporter* progress) {
  ParallelFor(box.lo[2], box.hi[2], [&](int64_t k) {
    slices.Slice(k, region.Slice(k - box.lo[2]));
    if (progress) progress->Add(1);
  });
}

}  // namespace

std::unique_ptr<Background::RegionSlices> Background::SlicesOf(const ImageKey& key,
                                                               const Extent3& whole,
                                                               const VoxelBox& box) const {
  Grid3<double> region(
      Extent3{box.hi[0] - box.lo[0], box.hi[1] - box.lo[1], box.hi[2] - box.lo[2]});
  GenerateRegion(key, whole, box, region);
  return std::make_unique<WholeRegionSlices>(std::move(region), box.lo[2]);
}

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
  // Smallest word with value >= 0 and smallest with value > 255, by the same bisection.
  auto first_word = [&](auto reaches) {
    uint64_t lo = 0, hi = kWords;
    while (lo < hi) {
      const uint64_t mid = lo + (hi - lo) / 2;
      if (reaches(ValueFromWord(static_cast<uint32_t>(mid))))
        hi = mid;
      else
        lo = mid + 1;
    }
    return lo;
  };
  clip_words_ = {first_word([](double v) { return v >= 0.0; }),
                 first_word([](double v) { return v > 255.0; })};
  guide_.resize(size_t{1} << (32 - kGuideShift));
  for (size_t cell = 0; cell < guide_.size(); ++cell)
    guide_[cell] = QuantizeGray(ValueFromWord(static_cast<uint32_t>(cell << kGuideShift)));
}

void WhiteNoise::GrayLevelsFromWords(const uint32_t* __restrict words, size_t n,
                                     uint8_t* __restrict out) const {
  const uint8_t* __restrict guide = guide_.data();
  const uint64_t* __restrict thresholds = thresholds_.data();
  for (size_t p = 0; p < n; ++p) out[p] = GrayFrom(guide, thresholds, words[p]);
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

namespace {

// Voxel (i, j, k) of a box from word i + nx (j + ny k) of the image's stream.
class WhiteSlices final : public Background::RegionSlices {
 public:
  WhiteSlices(const WhiteNoise& noise, const ImageKey& key, const Extent3& whole,
              const VoxelBox& box)
      : noise_(noise), stream_(noise.StreamFor(key)), whole_(whole), box_(box) {}
  void Slice(int64_t k, double* out) const override {
    const int64_t w = box_.hi[0] - box_.lo[0];
    for (int64_t j = box_.lo[1]; j < box_.hi[1]; ++j, out += w) {
      const int64_t first = box_.lo[0] + whole_.nx * (j + whole_.ny * k);
      for (int64_t i = 0; i < w; ++i)
        out[i] = noise_.ValueFromWord(stream_.WordAt(static_cast<uint64_t>(first + i)));
    }
  }

 private:
  const WhiteNoise& noise_;
  RandomStream stream_;
  Extent3 whole_;
  VoxelBox box_;
};

}  // namespace

void WhiteNoise::GenerateRegion(const ImageKey& key, const Extent3& whole, const VoxelBox& box,
                                Grid3<double>& region) const {
  if (engine_ == RandomEngine::kMt19937) return Background::GenerateRegion(key, whole, box, region);
  FillRegion(WhiteSlices(*this, key, whole, box), box, region, nullptr);
}

std::unique_ptr<Background::RegionSlices> WhiteNoise::SlicesOf(const ImageKey& key,
                                                               const Extent3& whole,
                                                               const VoxelBox& box) const {
  if (engine_ == RandomEngine::kMt19937) return Background::SlicesOf(key, whole, box);
  return std::make_unique<WhiteSlices>(*this, key, whole, box);
}

// ---------------------------------------------------------------------------------------------
// Lumpy

LumpyBackground::LumpyBackground(const LumpyParams& params, uint64_t seed)
    : params_(params), seed_(seed) {
  STEREOBS_CHECK(params.width > 0.0 && params.density >= 0.0);
}

std::vector<LumpyBackground::Lump> LumpyBackground::DrawLumps(const ImageKey& key,
                                                              const Extent3& e) const {
  CounterRng rng(
      RandomStream{seed_, Stream::kLumps, static_cast<uint32_t>(key.hypothesis), key.index});
  const uint64_t count =
      rng.Poisson(params_.density * (static_cast<double>(e.Count()) / kDensityVoxels));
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

// The same, within voxels [lo, hi) of the axis.
IndexRange Within(IndexRange r, int64_t lo, int64_t hi) {
  return {std::max(r.lo, lo), std::min(r.hi, hi - 1)};
}

VoxelBox WholeBox(const Extent3& e) { return {{0, 0, 0}, {e.nx, e.ny, e.nz}}; }

// A lump's rows are whole multiples of this many floats (a 512-bit vector).
constexpr size_t kLumpRowPad = 16;

// One lump's part of one slice: for each of its `rows` rows j, a_j = az gy[j], then
// row_j[i] += a_j gx[i] over its `columns` columns: one multiplication and one addition per
// element, whatever the vector width the processor's clone uses (no fused multiply-add:
// -ffp-contract=off). One call per lump and slice, so that the clone's dispatch and the loop's
// set-up are not paid per row.
__attribute__((target_clones("avx512f", "avx2", "default"))) void AddLumpSlice(
    float* __restrict first_row, int64_t row_stride, const float* __restrict gx, int64_t columns,
    const float* __restrict gy, int64_t rows, float az) {
  for (int64_t j = 0; j < rows; ++j) {
    const float a = az * gy[j];
    float* __restrict row = first_row + j * row_stride;
    for (int64_t i = 0; i < columns; ++i) row[i] += a * gx[i];
  }
}

// A lump's separable factors over the voxels of the box it reaches.
struct LumpFactors {
  IndexRange x, y, z;
  std::vector<float> gx, gy, gz;
};

// The lumps reaching a box, each with its factors tabulated over it.
class LumpySlices final : public Background::RegionSlices {
 public:
  LumpySlices(std::vector<LumpFactors> factors, const VoxelBox& box, float amplitude, double dc)
      : factors_(std::move(factors)), box_(box), amplitude_(amplitude), dc_(dc) {}

  // The lumps in their drawn order, in single precision, in SIMD rows (each voxel the same
  // operations in the same order, so any vector width gives the same bits), then DC in
  // double: each voxel the same sum whatever the box and the thread count.
  void Slice(int64_t k, double* out) const override {
    const int64_t w = box_.hi[0] - box_.lo[0], h = box_.hi[1] - box_.lo[1];
    std::vector<float> sum(static_cast<size_t>(w * h) + kLumpRowPad, 0.0f);
    for (const LumpFactors& f : factors_) {
      if (k < f.z.lo || k > f.z.hi) continue;
      const float az = amplitude_ * f.gz[static_cast<size_t>(k - f.z.lo)];
      AddLumpSlice(sum.data() + (f.y.lo - box_.lo[1]) * w + (f.x.lo - box_.lo[0]), w, f.gx.data(),
                   static_cast<int64_t>(f.gx.size()), f.gy.data(), f.y.hi - f.y.lo + 1, az);
    }
    for (int64_t n = 0; n < w * h; ++n)
      out[n] = dc_ + static_cast<double>(sum[static_cast<size_t>(n)]);
  }

 private:
  std::vector<LumpFactors> factors_;
  VoxelBox box_;
  float amplitude_;
  double dc_;
};

}  // namespace

void LumpyBackground::Generate(const ImageKey& key, Grid3<double>& field,
                               ProgressReporter* progress) const {
  const VoxelBox box = WholeBox(field.extent());
  FillRegion(*SlicesOf(key, field.extent(), box), box, field, progress);
}

void LumpyBackground::GenerateRegion(const ImageKey& key, const Extent3& whole, const VoxelBox& box,
                                     Grid3<double>& region) const {
  FillRegion(*SlicesOf(key, whole, box), box, region, nullptr);
}

std::unique_ptr<Background::RegionSlices> LumpyBackground::SlicesOf(const ImageKey& key,
                                                                    const Extent3& e,
                                                                    const VoxelBox& box) const {
  const std::vector<Lump> lumps = DrawLumps(key, e);
  const double s = params_.width, radius = kCutoffWidths * s;
  const double inv_two_s2 = 1.0 / (2.0 * s * s);
  // Separable: exp(-|d|^2/2s^2) = gx gy gz, each factor tabulated once per lump and axis, over
  // the voxels of the box it reaches; lumps that miss the box are left out.
  std::vector<LumpFactors> factors;
  std::vector<const Lump*> reaching;
  for (const Lump& l : lumps) {
    LumpFactors f;
    f.x = Within(RangeAround(l.x, radius, e.nx), box.lo[0], box.hi[0]);
    f.y = Within(RangeAround(l.y, radius, e.ny), box.lo[1], box.hi[1]);
    f.z = Within(RangeAround(l.z, radius, e.nz), box.lo[2], box.hi[2]);
    if (f.x.empty() || f.y.empty() || f.z.empty()) continue;
    factors.push_back(std::move(f));
    reaching.push_back(&l);
  }
  auto tabulate = [&](double c, const IndexRange& range, std::vector<float>& g) {
    for (int64_t i = range.lo; i <= range.hi; ++i) {
      const double d = static_cast<double>(i) - c;
      g.push_back(static_cast<float>(PortableExp(-d * d * inv_two_s2)));
    }
  };
  ParallelFor(0, static_cast<int64_t>(factors.size()), [&](int64_t n) {
    const Lump& l = *reaching[static_cast<size_t>(n)];
    LumpFactors& f = factors[static_cast<size_t>(n)];
    tabulate(l.x, f.x, f.gx);
    // Zeros to whole vectors, so that AddLumpSlice's rows have no scalar remainder: the extra
    // columns add +0 to voxels of the slice's buffer (its slack included), which leaves them
    // as they are (a sum that starts at +0 is never -0).
    f.gx.resize((f.gx.size() + kLumpRowPad - 1) / kLumpRowPad * kLumpRowPad, 0.0f);
    tabulate(l.y, f.y, f.gy);
    tabulate(l.z, f.z, f.gz);
  });
  return std::make_unique<LumpySlices>(std::move(factors), box,
                                       static_cast<float>(params_.amplitude), params_.dc);
}

// ---------------------------------------------------------------------------------------------
// Clustered lumpy

ClusteredLumpyBackground::ClusteredLumpyBackground(const ClusteredLumpyParams& params,
                                                   uint64_t seed)
    : params_(params), seed_(seed) {
  STEREOBS_CHECK(params.cutoff_radius > 0.0);
  for (int a = 0; a < 3; ++a) {
    inverse_length_[a] = 1.0 / params.blob_length[a];
    inverse_length_f_[a] = static_cast<float>(inverse_length_[a]);
  }
  alpha_f_ = static_cast<float>(params.alpha);
  beta_f_ = static_cast<float>(params.beta);
  beta_half_ = params.beta == 0.5;
}

std::vector<ClusteredLumpyBackground::Blob> ClusteredLumpyBackground::DrawBlobs(
    const ImageKey& key, const Extent3& e) const {
  CounterRng rng(
      RandomStream{seed_, Stream::kClusters, static_cast<uint32_t>(key.hypothesis), key.index});
  std::vector<Blob> blobs;
  const uint64_t clusters =
      rng.Poisson(params_.cluster_density * (static_cast<double>(e.Count()) / kDensityVoxels));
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

float ClusteredLumpyBackground::FastProfile(float dx, float dy, float dz) const {
  const float rho2 = dx * dx + dy * dy + dz * dz;
  if (rho2 == 0.0f) return 1.0f;
  const float rho = std::sqrt(rho2);
  const float x = dx * inverse_length_f_[0], y = dy * inverse_length_f_[1],
              z = dz * inverse_length_f_[2];
  const float t = x * x + y * y + z * z;
  const float scaled =
      beta_half_ ? std::sqrt(t / rho) : std::pow(rho, beta_f_ - 1.0f) * std::sqrt(t);
  return std::exp(-alpha_f_ * scaled);
}

double ClusteredLumpyBackground::BlobProfile(double dx, double dy, double dz) const {
  const double rho2 = dx * dx + dy * dy + dz * dz;
  if (rho2 == 0.0) return 1.0;
  const double rho = std::sqrt(rho2);
  if (rho > params_.cutoff_radius) return 0.0;
  const auto& inv = inverse_length_;
  // L(r) = rho / sqrt(t) with t = sum (d_i / L_i)^2, so alpha rho^beta / L = alpha rho^(beta-1)
  // sqrt(t).
  const double x = dx * inv[0], y = dy * inv[1], z = dz * inv[2];
  const double t = x * x + y * y + z * z;
  // rho^(beta - 1) sqrt(t); for Bochud's beta = 1/2, sqrt(t / rho) without pow.
  const double scaled =
      params_.beta == 0.5 ? std::sqrt(t / rho) : std::pow(rho, params_.beta - 1.0) * std::sqrt(t);
  return std::exp(-params_.alpha * scaled);
}

void ClusteredLumpyBackground::Generate(const ImageKey& key, Grid3<double>& field,
                                        ProgressReporter* progress) const {
  const VoxelBox box = WholeBox(field.extent());
  FillRegion(*SlicesOf(key, field.extent(), box), box, field, progress);
}

void ClusteredLumpyBackground::GenerateRegion(const ImageKey& key, const Extent3& whole,
                                              const VoxelBox& box, Grid3<double>& region) const {
  FillRegion(*SlicesOf(key, whole, box), box, region, nullptr);
}

namespace {

// What BlobExponents takes beside the row: 1 / L and alpha in single precision.
struct BlobLanes {
  std::array<float, 3> inverse_length;
  float alpha;
};

// The blobs whose cut-off sphere reaches a box, in their drawn order.
class ClusteredSlices final : public Background::RegionSlices {
 public:
  using Blob = ClusteredLumpyBackground::Blob;
  // Bochud's beta = 1/2 (the exponents in SIMD lanes, BlobExponents) when `lanes` is given.
  ClusteredSlices(const ClusteredLumpyBackground& background, const ClusteredLumpyParams& params,
                  std::optional<BlobLanes> lanes, std::vector<Blob> blobs, const Extent3& e,
                  const VoxelBox& box)
      : background_(background),
        params_(params),
        lanes_(lanes),
        blobs_(std::move(blobs)),
        e_(e),
        box_(box) {}
  void Slice(int64_t k, double* out) const override;

 private:
  const ClusteredLumpyBackground& background_;
  ClusteredLumpyParams params_;
  std::optional<BlobLanes> lanes_;
  std::vector<Blob> blobs_;
  Extent3 e_;
  VoxelBox box_;
};

}  // namespace

std::unique_ptr<Background::RegionSlices> ClusteredLumpyBackground::SlicesOf(
    const ImageKey& key, const Extent3& e, const VoxelBox& box) const {
  const double radius = params_.cutoff_radius;
  std::vector<Blob> blobs;
  for (const Blob& b : DrawBlobs(key, e)) {
    bool reaches = true;
    for (int a = 0; a < 3; ++a)
      reaches = reaches && b.centre[a] + radius >= static_cast<double>(box.lo[a]) &&
                b.centre[a] - radius <= static_cast<double>(box.hi[a] - 1);
    if (reaches) blobs.push_back(b);
  }
  std::optional<BlobLanes> lanes;
  if (beta_half_) lanes = BlobLanes{inverse_length_f_, alpha_f_};
  return std::make_unique<ClusteredSlices>(*this, params_, lanes, std::move(blobs), e, box);
}

void ClusteredSlices::Slice(int64_t k, double* slice) const {
  const ClusteredLumpyParams& p = params_;
  const VoxelBox& box = box_;
  const Extent3& e = e_;
  const double radius = p.cutoff_radius;
  const int64_t w = box.hi[0] - box.lo[0], h = box.hi[1] - box.lo[1];
  std::fill(slice, slice + w * h, p.dc);
  std::vector<float> dx, exponent;
  for (const Blob& b : blobs_) {
    const double dz = static_cast<double>(k) - b.centre[2];
    if (std::fabs(dz) > radius) continue;
    const double r2_xy = radius * radius - dz * dz;
    const IndexRange ys =
        Within(RangeAround(b.centre[1], std::sqrt(r2_xy), e.ny), box.lo[1], box.hi[1]);
    const auto& R = b.rotation;
    for (int64_t j = ys.lo; j <= ys.hi; ++j) {
      const double dy = static_cast<double>(j) - b.centre[1];
      // The chord of the cut-off sphere along this row (the blob is zero beyond it).
      const double r2_x = r2_xy - dy * dy;
      if (r2_x < 0) continue;
      const IndexRange xs =
          Within(RangeAround(b.centre[0], std::sqrt(r2_x), e.nx), box.lo[0], box.hi[0]);
      double* row = slice + (j - box.lo[1]) * w - box.lo[0];
      // Offset in the blob's axes, R^T d, in single precision: the row's part once, then one
      // step of the first column of R per voxel.
      const auto fu = static_cast<float>(R[3] * dy + R[6] * dz),
                 fv = static_cast<float>(R[4] * dy + R[7] * dz),
                 fw = static_cast<float>(R[5] * dy + R[8] * dz);
      const auto r0 = static_cast<float>(R[0]), r1 = static_cast<float>(R[1]),
                 r2 = static_cast<float>(R[2]);
      if (lanes_) {
        // The exponents of the row in SIMD lanes, then the same exponentials one by one.
        const int64_t n = xs.hi - xs.lo + 1;
        if (n <= 0) continue;
        dx.resize(static_cast<size_t>(n));
        exponent.resize(static_cast<size_t>(n));
        for (int64_t i = xs.lo; i <= xs.hi; ++i)
          dx[static_cast<size_t>(i - xs.lo)] =
              static_cast<float>(static_cast<double>(i) - b.centre[0]);
        BlobExponents({fu, fv, fw, {r0, r1, r2}, lanes_->inverse_length, lanes_->alpha}, dx.data(),
                      n, exponent.data());
        for (int64_t i = xs.lo; i <= xs.hi; ++i)
          row[i] +=
              p.amplitude * static_cast<double>(std::exp(exponent[static_cast<size_t>(i - xs.lo)]));
        continue;
      }
      for (int64_t i = xs.lo; i <= xs.hi; ++i) {
        const auto dx_i = static_cast<float>(static_cast<double>(i) - b.centre[0]);
        row[i] += p.amplitude * static_cast<double>(background_.FastProfile(
                                    fu + r0 * dx_i, fv + r1 * dx_i, fw + r2 * dx_i));
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------
// From a file

FileBackground::FileBackground(Grid3<double> volume, std::string path)
    : volume_(std::move(volume)), path_(std::move(path)) {}

void FileBackground::GenerateRegion(const ImageKey&, const Extent3& whole, const VoxelBox& box,
                                    Grid3<double>& region) const {
  STEREOBS_CHECK(whole == volume_.extent());
  region = Crop(volume_, box);
}

void FileBackground::Generate(const ImageKey&, Grid3<double>& field,
                              ProgressReporter* progress) const {
  STEREOBS_CHECK(field.extent() == volume_.extent());
  std::copy(volume_.data(), volume_.data() + volume_.size(), field.data());
  if (progress) progress->Add(field.extent().nz);
}

}  // namespace stereobs::object
