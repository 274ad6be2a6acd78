// The backgrounds: white Gaussian noise (the paper's), lumpy (Rolland & Barrett 1992), clustered
// lumpy (Bochud, Abbey & Eckstein 1999), and a volume read from a file. Formulas and parameters:
// docs/volumes.md. Coordinates are voxel indices: voxel (i, j, k) has its centre at (i, j, k).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "stereobs/core/random.h"
#include "stereobs/object/background.h"

namespace stereobs::object {

enum class RandomEngine {
  kPhilox,   // counter-based, the default: reproducible on any thread count and machine
  kMt19937,  // the paper's Mersenne Twister with std::normal_distribution, for comparison only
};

// b = mean + stddev z, z ~ N(0, 1) independent per voxel. With Philox, voxel n of an image takes
// word n of its kBackgroundVoxels stream, u = (w + 1/2) / 2^32 and z = Phi^-1(u).
class WhiteNoise final : public Background {
 public:
  WhiteNoise(double mean, double stddev, uint64_t seed, RandomEngine engine);

  void Generate(const ImageKey& key, Grid3<double>& field,
                ProgressReporter* progress = nullptr) const override;
  void GenerateRegion(const ImageKey& key, const Extent3& whole, const VoxelBox& box,
                      Grid3<double>& region) const override;
  std::unique_ptr<RegionSlices> SlicesOf(const ImageKey& key, const Extent3& whole,
                                         const VoxelBox& box) const override;
  std::string Name() const override { return "white"; }

  RandomEngine engine() const { return engine_; }
  RandomStream StreamFor(const ImageKey& key) const;
  double ValueFromWord(uint32_t w) const;
  // QuantizeGray(ValueFromWord(w)) by an exact table lookup: the thresholds are found by
  // bisection on ValueFromWord itself, so both agree for every word.
  uint8_t GrayFromWord(uint32_t w) const { return GrayFrom(guide_.data(), thresholds_.data(), w); }
  // GrayFromWord(words[p]) into out[p] for p < n; the tables' addresses kept in registers,
  // where stores through out (a byte pointer, which may alias anything) would reload them.
  void GrayLevelsFromWords(const uint32_t* words, size_t n, uint8_t* out) const;
  // The words whose values clip: below the first the value is below 0, from the second on
  // above 255.
  std::pair<uint64_t, uint64_t> ClipWords() const { return clip_words_; }
  // thresholds()[g] is the smallest word whose gray level is at least g (2^32 if none).
  const std::array<uint64_t, 257>& thresholds() const { return thresholds_; }

 private:
  // The lookup itself: the guide's level for w's cell, then the thresholds above it.
  static uint8_t GrayFrom(const uint8_t* __restrict guide, const uint64_t* __restrict thresholds,
                          uint32_t w) {
    unsigned v = guide[w >> kGuideShift];
    while (w >= thresholds[v + 1]) ++v;
    return static_cast<uint8_t>(v);
  }
  static constexpr int kGuideShift = 16;  // 65536 guide cells, 64 KiB
  double mean_, stddev_;
  uint64_t seed_;
  RandomEngine engine_;
  std::array<uint64_t, 257> thresholds_{};
  std::pair<uint64_t, uint64_t> clip_words_;
  std::vector<uint8_t> guide_;
};

// Lumps and clusters are counted per 256^3 voxels (a density), so that a smaller or larger
// volume has the same statistics: a volume of N voxels has Kbar = density N / 256^3.
inline constexpr double kDensityVoxels = 256.0 * 256.0 * 256.0;

struct LumpyParams {
  double dc = 118;        // DC
  double density = 1000;  // mean number of lumps per 256^3 voxels
  double amplitude = 20;  // a
  double width = 8;       // s, in voxels
};

// b(r) = DC + sum_{n<K} a exp(-|r - c_n|^2 / (2 s^2)), K ~ Poisson(Kbar), Kbar = density
// N / 256^3, c_n uniform in the volume. Each lump is cut off beyond 5 s (where it is below
// 4e-6 a).
class LumpyBackground final : public Background {
 public:
  struct Lump {
    double x, y, z;
  };
  static constexpr double kCutoffWidths = 5.0;

  LumpyBackground(const LumpyParams& params, uint64_t seed);
  void Generate(const ImageKey& key, Grid3<double>& field,
                ProgressReporter* progress = nullptr) const override;
  // Only the lumps that reach the box, only over the box.
  void GenerateRegion(const ImageKey& key, const Extent3& whole, const VoxelBox& box,
                      Grid3<double>& region) const override;
  std::unique_ptr<RegionSlices> SlicesOf(const ImageKey& key, const Extent3& whole,
                                         const VoxelBox& box) const override;
  std::string Name() const override { return "lumpy"; }
  std::vector<Lump> DrawLumps(const ImageKey& key, const Extent3& extent) const;

 private:
  LumpyParams params_;
  uint64_t seed_;
};

struct ClusteredLumpyParams {
  double dc = 100;
  double amplitude = 10;
  double cluster_density = 200;   // mean number of clusters per 256^3 voxels
  double blobs_per_cluster = 20;  // Nbar, mean number of blobs in a cluster
  double cluster_spread = 12;     // sigma of blob positions around their cluster centre
  std::array<double, 3> blob_length = {5, 2, 2};  // Lx, Ly, Lz of the blob's ellipsoid
  double alpha = 2.1;
  double beta = 0.5;
  double cutoff_radius = 12;  // blobs are zero beyond this distance from their centre
};

// b(r) = DC + a sum_k sum_n l(R_kn^T (r - c_k - r_kn)), K ~ Poisson(Kbar) clusters (Kbar =
// cluster_density N / 256^3) with centres
// c_k uniform in the volume, N_k ~ Poisson(Nbar) blobs each at offset r_kn ~ N(0, sigma^2 I) with
// a uniformly random orientation R_kn; the blob is l(r) = exp(-alpha |r|^beta / L(r)), L(r) the
// radius of the ellipsoid with semi-axes (Lx, Ly, Lz) in the direction of r.
class ClusteredLumpyBackground final : public Background {
 public:
  struct Blob {
    std::array<double, 3> centre;
    std::array<double, 9> rotation;  // row-major, columns are the blob's axes
  };

  ClusteredLumpyBackground(const ClusteredLumpyParams& params, uint64_t seed);
  void Generate(const ImageKey& key, Grid3<double>& field,
                ProgressReporter* progress = nullptr) const override;
  void GenerateRegion(const ImageKey& key, const Extent3& whole, const VoxelBox& box,
                      Grid3<double>& region) const override;
  std::unique_ptr<RegionSlices> SlicesOf(const ImageKey& key, const Extent3& whole,
                                         const VoxelBox& box) const override;
  std::string Name() const override { return "clustered_lumpy"; }
  std::vector<Blob> DrawBlobs(const ImageKey& key, const Extent3& extent) const;
  // l at offset d from the blob centre, in the blob's own axes.
  double BlobProfile(double dx, double dy, double dz) const;
  // BlobProfile in single precision, inside the cut-off sphere: what Generate adds.
  float FastProfile(float dx, float dy, float dz) const;

 private:
  ClusteredLumpyParams params_;
  uint64_t seed_;

  std::array<double, 3> inverse_length_;  // 1 / L
  std::array<float, 3> inverse_length_f_;
  float alpha_f_, beta_f_;
  bool beta_half_;
};

// One row of a blob for beta = 1/2, in single precision: the row's part of the offset in the
// blob's axes (fu, fv, fw), the first column of the rotation r, 1 / L and alpha.
struct BlobRow {
  float fu, fv, fw;
  std::array<float, 3> r, inverse_length;
  float alpha;
};
// exponent[i] = the exponent FastProfile takes the exponential of at column offset dx[i],
// for i < n, in SIMD lanes (blob_rows.cpp): FastProfile is exp(exponent), bit for bit.
void BlobExponents(const BlobRow& row, const float* dx, int64_t n, float* exponent);

// The same given volume for every image (noise, if any, comes from the imaging system).
class FileBackground final : public Background {
 public:
  FileBackground(Grid3<double> volume, std::string path);
  void Generate(const ImageKey& key, Grid3<double>& field,
                ProgressReporter* progress = nullptr) const override;
  void GenerateRegion(const ImageKey& key, const Extent3& whole, const VoxelBox& box,
                      Grid3<double>& region) const override;
  std::string Name() const override { return "file"; }
  const Extent3& extent() const { return volume_.extent(); }

 private:
  Grid3<double> volume_;
  std::string path_;
};

}  // namespace stereobs::object
