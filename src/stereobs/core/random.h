// Counter-based random numbers (Random123 Philox4x32-10).
//
// Every random number in a study is a pure function of (seed, stream, hypothesis, image index,
// position in the stream): the 64-bit seed is the Philox key, and the counter is
//   ctr = { block_lo, block_hi, image_index, stream << 8 | hypothesis }.
// One block gives four 32-bit words. Results therefore do not depend on thread count or work
// order, and any image (or any voxel of it) can be regenerated alone.
//
//   RandomStream s{seed, Stream::kBackgroundVoxels, hypothesis, image_index};
//   uint32_t w = s.WordAt(voxel);           // random access
//   CounterRng rng(s);                       // or sequential draws
//   double z = rng.Normal();
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace stereobs {

// The independent streams of one image. Values are part of the reproducibility contract:
// changing one changes every result drawn from it.
enum class Stream : uint32_t {
  kBackgroundVoxels = 1,
  kLumps = 2,
  kClusters = 3,
  kImagingNoise = 4,
  kDisplayNoise = 5,
  kInternalNoise = 6,
  kBootstrap = 7,         // resamples of test images for comparisons (stats/comparison.h)
  kCollection = 8,        // which volume of a collection, where, and whether flipped
  kEstimationDraws = 9,   // the signal parameters of each image of the estimation task
  kSearchLocations = 10,  // where each signal-present image of the search task holds its lesion
};

struct RandomStream {
  uint64_t seed = 0;
  Stream stream = Stream::kBackgroundVoxels;
  uint32_t hypothesis = 0;
  uint32_t image_index = 0;

  // Words 4b .. 4b+3 of the stream.
  std::array<uint32_t, 4> Block(uint64_t b) const;
  uint32_t WordAt(uint64_t w) const { return Block(w >> 2)[w & 3]; }
  // Words 4 first .. 4 (first + count) - 1, the same as Block() gives, computed many blocks at a
  // time in SIMD lanes (PhiloxBlocks, philox_lanes.h).
  void Words(uint64_t first_block, size_t count, uint32_t* out) const;
  // Several runs' words one after another into `out`: run r is blocks [first[r], first[r] +
  // count[r]). The same words as Words on each run, with the vector lanes filled across the
  // runs: the rows of a region are runs of about ten blocks each.
  void WordsOfRuns(const uint64_t* first, const uint64_t* count, size_t runs, uint32_t* out) const;
  // The k-th 52-bit uniform of the stream, from words 2k and 2k+1, in (0, 1).
  double UniformAt(uint64_t k) const;
  // Phi^-1 of UniformAt(k): an exact, portable standard normal draw.
  double NormalAt(uint64_t k) const;
};

// A 32-bit word as a uniform in (0, 1): (w + 1/2) / 2^32, exact in double.
inline double UniformFromWord(uint32_t w) { return (static_cast<double>(w) + 0.5) * 0x1p-32; }

// Two words as a uniform in (0, 1) on the grid (m + 1/2) / 2^52, exact in double (53 bits
// would round the largest value up to 1).
inline double UniformFromWords(uint32_t hi, uint32_t lo) {
  const uint64_t bits = ((static_cast<uint64_t>(hi) << 32) | lo) >> 12;
  return (static_cast<double>(bits) + 0.5) * 0x1p-52;
}

// UniformFromWords(words[2 i], words[2 i + 1]) into out[i] for i < n, in a loop the compiler
// vectorizes: the 52-bit integer becomes a double by its bits under 2^52's exponent, less 2^52
// (exact, as the conversion is), where a 64-bit integer conversion has no vector instruction
// before AVX-512.
void UniformsFromWordPairs(const uint32_t* words, size_t n, double* out);

// Sequential draws from one stream, starting at a given block.
class CounterRng {
 public:
  explicit CounterRng(const RandomStream& stream, uint64_t first_block = 0)
      : stream_(stream), block_(first_block) {}

  uint32_t NextWord();
  double Uniform();  // 52 bits, in (0, 1)
  double Normal();   // standard normal, by inversion
  // Poisson(mean) by inversion of the CDF in pieces of mean at most 128, so that e^-mean never
  // underflows; exact up to the resolution of the uniforms.
  uint64_t Poisson(double mean);

 private:
  RandomStream stream_;
  uint64_t block_;
  std::array<uint32_t, 4> words_{};
  int used_ = 4;
};

}  // namespace stereobs
