#include "stereobs/object/object_model.h"

#include <algorithm>

#include "stereobs/core/check.h"
#include "stereobs/core/parallel.h"
#include "stereobs/object/backgrounds.h"

namespace stereobs::object {

ObjectModel::ObjectModel(Extent3 extent, VoxelType voxel_type, uint64_t seed,
                         std::shared_ptr<const Background> background,
                         std::shared_ptr<const Signal> signal, ImagingSystem imaging)
    : extent_(extent),
      voxel_type_(voxel_type),
      seed_(seed),
      background_(std::move(background)),
      signal_(std::move(signal)),
      imaging_(imaging) {
  STEREOBS_CHECK(background_ != nullptr);
}

bool ObjectModel::UsesGrayFastPath() const {
  const auto* white = dynamic_cast<const WhiteNoise*>(background_.get());
  return white && white->engine() == RandomEngine::kPhilox && voxel_type_ == VoxelType::kUint8 &&
         imaging_.IsIdentity();
}

uint64_t ObjectModel::PeakBytes() const {
  const uint64_t voxels = static_cast<uint64_t>(extent_.Count());
  const uint64_t out = voxels * (voxel_type_ == VoxelType::kUint8 ? 1 : 4);
  return UsesGrayFastPath() ? out : out + voxels * sizeof(double);
}

Volume ObjectModel::Generate(const ImageKey& key, ProgressReporter* progress) const {
  if (UsesGrayFastPath()) return GenerateWhiteGray(key, progress);
  return GenerateReference(key, progress);
}

namespace {

template <typename T>
Grid3<T> Crop(const Grid3<T>& g, const VoxelBox& b) {
  Grid3<T> out(Extent3{b.hi[0] - b.lo[0], b.hi[1] - b.lo[1], b.hi[2] - b.lo[2]});
  for (int64_t k = b.lo[2]; k < b.hi[2]; ++k)
    for (int64_t j = b.lo[1]; j < b.hi[1]; ++j)
      std::copy(&g(b.lo[0], j, k), &g(b.lo[0], j, k) + (b.hi[0] - b.lo[0]),
                &out(0, j - b.lo[1], k - b.lo[2]));
  return out;
}

}  // namespace

Volume ObjectModel::GenerateRegion(const ImageKey& key, const VoxelBox& box) const {
  STEREOBS_CHECK(!box.empty());
  for (int a = 0; a < 3; ++a)
    STEREOBS_CHECK(box.lo[a] >= 0 && box.hi[a] <= (a == 0   ? extent_.nx
                                                   : a == 1 ? extent_.ny
                                                            : extent_.nz));
  if (!UsesGrayFastPath())
    return std::visit([&](const auto& g) -> Volume { return Crop(g, box); }, Generate(key));
  const auto& white = static_cast<const WhiteNoise&>(*background_);
  const RandomStream stream = white.StreamFor(key);
  const bool with_signal = signal_ && key.hypothesis == Hypothesis::kPresent;
  const int64_t w = box.hi[0] - box.lo[0], h = box.hi[1] - box.lo[1];
  Grid3<uint8_t> out(Extent3{w, h, box.hi[2] - box.lo[2]});
  ParallelFor(box.lo[2], box.hi[2], [&](int64_t k) {
    std::vector<uint32_t> words(static_cast<size_t>(4 * (w / 4 + 2)));
    for (int64_t j = box.lo[1]; j < box.hi[1]; ++j) {
      // Voxel (i, j, k) takes word i + nx (j + ny k) of the stream, as in the whole volume.
      const uint64_t first = static_cast<uint64_t>(box.lo[0] + extent_.nx * (j + extent_.ny * k));
      const uint64_t block0 = first / 4, block1 = (first + static_cast<uint64_t>(w) + 3) / 4;
      stream.Words(block0, static_cast<size_t>(block1 - block0), words.data());
      uint8_t* row = &out(0, j - box.lo[1], k - box.lo[2]);
      for (int64_t i = 0; i < w; ++i) {
        const uint32_t word =
            words[static_cast<size_t>(first - 4 * block0) + static_cast<size_t>(i)];
        const int64_t gi = box.lo[0] + i;
        const double s = with_signal ? signal_->ValueAt(gi, j, k) : 0.0;
        row[i] = s == 0.0 ? white.GrayFromWord(word) : QuantizeGray(white.ValueFromWord(word) + s);
      }
    }
  });
  return out;
}

Grid3<uint8_t> ObjectModel::GenerateWhiteGray(const ImageKey& key,
                                              ProgressReporter* progress) const {
  const auto& white = static_cast<const WhiteNoise&>(*background_);
  const RandomStream stream = white.StreamFor(key);
  const bool with_signal = signal_ && key.hypothesis == Hypothesis::kPresent;
  const VoxelBox support = with_signal ? signal_->Support(extent_) : VoxelBox{};
  Grid3<uint8_t> out(extent_);
  const int64_t nx = extent_.nx, ny = extent_.ny, per_slice = nx * ny;
  ParallelFor(0, extent_.nz, [&](int64_t k) {
    uint8_t* slice = out.Slice(k);
    const uint64_t first = static_cast<uint64_t>(k * per_slice);
    int64_t n = 0;
    for (; (first + static_cast<uint64_t>(n)) % 4 != 0 && n < per_slice; ++n)
      slice[n] = white.GrayFromWord(stream.WordAt(first + static_cast<uint64_t>(n)));
    // Whole Philox blocks, a chunk at a time (small enough to stay in L1).
    constexpr int64_t kChunkBlocks = 256;
    uint32_t words[4 * kChunkBlocks];
    while (n + 4 <= per_slice) {
      const int64_t blocks = std::min<int64_t>(kChunkBlocks, (per_slice - n) / 4);
      stream.Words((first + static_cast<uint64_t>(n)) / 4, static_cast<size_t>(blocks), words);
      for (int64_t w = 0; w < 4 * blocks; ++w) slice[n + w] = white.GrayFromWord(words[w]);
      n += 4 * blocks;
    }
    for (; n < per_slice; ++n)
      slice[n] = white.GrayFromWord(stream.WordAt(first + static_cast<uint64_t>(n)));
    if (progress) progress->Add(1);
    if (!with_signal || k < support.lo[2] || k >= support.hi[2]) return;
    // Inside the signal's support the gray level is quantize(b + s), from the same word.
    for (int64_t j = support.lo[1]; j < support.hi[1]; ++j) {
      for (int64_t i = support.lo[0]; i < support.hi[0]; ++i) {
        const double s = signal_->ValueAt(i, j, k);
        if (s == 0.0) continue;
        const int64_t m = i + nx * j;
        const double b = white.ValueFromWord(stream.WordAt(first + static_cast<uint64_t>(m)));
        slice[m] = QuantizeGray(b + s);
      }
    }
  });
  return out;
}

Volume ObjectModel::GenerateReference(const ImageKey& key, ProgressReporter* progress) const {
  Grid3<double> field(extent_);
  background_->Generate(key, field, progress);
  if (signal_ && key.hypothesis == Hypothesis::kPresent) {
    const VoxelBox box = signal_->Support(extent_);
    ParallelFor(box.lo[2], box.hi[2], [&](int64_t k) {
      for (int64_t j = box.lo[1]; j < box.hi[1]; ++j)
        for (int64_t i = box.lo[0]; i < box.hi[0]; ++i) field(i, j, k) += signal_->ValueAt(i, j, k);
    });
  }
  imaging_.Apply(seed_, key, field);
  const int64_t per_slice = extent_.nx * extent_.ny;
  if (voxel_type_ == VoxelType::kUint8) {
    Grid3<uint8_t> out(extent_);
    ParallelFor(0, extent_.nz, [&](int64_t k) {
      const double* in = field.Slice(k);
      uint8_t* o = out.Slice(k);
      for (int64_t n = 0; n < per_slice; ++n) o[n] = QuantizeGray(in[n]);
    });
    return out;
  }
  Grid3<float> out(extent_);
  ParallelFor(0, extent_.nz, [&](int64_t k) {
    const double* in = field.Slice(k);
    float* o = out.Slice(k);
    for (int64_t n = 0; n < per_slice; ++n) o[n] = static_cast<float>(in[n]);
  });
  return out;
}

}  // namespace stereobs::object
