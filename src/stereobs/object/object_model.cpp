#include "stereobs/object/object_model.h"

#include <algorithm>
#include <atomic>
#include <cstdio>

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

std::string ObjectModel::Clipping::Warning() const {
  if (!(fraction() > kWarningFraction)) return "";
  char text[384];
  std::snprintf(text, sizeof text,
                "%.3g %% of the background's voxels fall outside [0, 255] and are clipped to gray "
                "levels 0 or 255 (more than %.1f %%): the volumes no longer have the "
                "background's statistics; lower the background's amplitude or contrast, or use "
                "volume.voxel_type = \"float32\"",
                100 * fraction(), 100 * kWarningFraction);
  return text;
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
  return Generate(key, progress, nullptr);
}

Volume ObjectModel::Generate(const ImageKey& key, ProgressReporter* progress,
                             Clipping* clipping) const {
  const VoxelBox whole{{0, 0, 0}, {extent_.nx, extent_.ny, extent_.nz}};
  if (UsesGrayFastPath()) return GenerateWhiteGray(key, whole, progress, clipping);
  return GenerateBox(key, whole, progress, clipping);
}

Volume ObjectModel::GenerateRegion(const ImageKey& key, const VoxelBox& box) const {
  return GenerateRegion(key, box, nullptr);
}

Volume ObjectModel::GenerateRegion(const ImageKey& key, const VoxelBox& box,
                                   Clipping* clipping) const {
  STEREOBS_CHECK(!box.empty());
  for (int a = 0; a < 3; ++a)
    STEREOBS_CHECK(box.lo[a] >= 0 && box.hi[a] <= (a == 0   ? extent_.nx
                                                   : a == 1 ? extent_.ny
                                                            : extent_.nz));
  Volume region;
  if (UsesGrayFastPath())
    region = GenerateWhiteGray(key, box, nullptr, clipping);
  else if (imaging_.blur_sigma > 0)  // the blur reads every voxel's neighbours
    region = std::visit([&](const auto& g) -> Volume { return Crop(g, box); },
                        Generate(key, nullptr, clipping));
  else
    region = GenerateBox(key, box, nullptr, clipping);
  std::visit([&](auto& g) { g.PlaceIn(box.lo, extent_); }, region);
  return region;
}

Grid3<uint8_t> ObjectModel::GenerateWhiteGray(const ImageKey& key, const VoxelBox& box,
                                              ProgressReporter* progress,
                                              Clipping* clipping) const {
  Grid3<uint8_t> out = WhiteGrayBackground(key, box, progress, clipping);
  AddWhiteGraySignal(key, box, out);
  return out;
}

Grid3<uint8_t> ObjectModel::WhiteGrayBackground(const ImageKey& key, const VoxelBox& box,
                                                ProgressReporter* progress,
                                                Clipping* clipping) const {
  const auto& white = static_cast<const WhiteNoise&>(*background_);
  const RandomStream stream = white.StreamFor(key);
  const int64_t w = box.hi[0] - box.lo[0], h = box.hi[1] - box.lo[1];
  Grid3<uint8_t> out(Extent3{w, h, box.hi[2] - box.lo[2]});
  // Rows of full width lie one after another in the stream: one run per slice then.
  const int64_t rows_per_run = w == extent_.nx ? h : 1, run = w * rows_per_run;
  // The background's values below 0 or above 255 are counted from the same words, when asked
  // (the signal changes a few voxels and is left out).
  const auto [clip_low, clip_high] = white.ClipWords();
  std::atomic<int64_t> clipped{0};
  ParallelFor(box.lo[2], box.hi[2], [&](int64_t k) {
    // Philox blocks a few at a time, so that the words stay in L1 until they are looked up;
    // the pieces of several rows (a region's rows are about ten blocks each) go together, so
    // that the vector lanes are full.
    constexpr uint64_t kChunkBlocks = 256;
    struct Piece {
      uint64_t pos, stop;  // its words
      uint8_t* out;
    };
    uint32_t words[4 * kChunkBlocks];
    uint64_t firsts[kChunkBlocks] = {}, counts[kChunkBlocks] = {};
    Piece pieces[kChunkBlocks];
    size_t n = 0;
    uint64_t blocks = 0;
    int64_t slice_clipped = 0;
    auto flush = [&] {
      stream.WordsOfRuns(firsts, counts, n, words);
      const uint32_t* run_words = words;
      for (size_t q = 0; q < n; ++q) {
        const Piece& piece = pieces[q];
        const uint32_t* w0 = run_words + (piece.pos - 4 * firsts[q]);
        const uint64_t len = piece.stop - piece.pos;
        white.GrayLevelsFromWords(w0, len, piece.out);
        if (clipping)
          for (uint64_t p = 0; p < len; ++p)
            slice_clipped += w0[p] < clip_low || w0[p] >= clip_high;
        run_words += 4 * counts[q];
      }
      n = 0, blocks = 0;
    };
    for (int64_t j0 = box.lo[1]; j0 < box.hi[1]; j0 += rows_per_run) {
      // Voxel (i, j, k) takes word i + nx (j + ny k) of the stream, whatever the box.
      const uint64_t first = static_cast<uint64_t>(box.lo[0] + extent_.nx * (j0 + extent_.ny * k));
      const uint64_t end = first + static_cast<uint64_t>(run);
      uint8_t* o = &out(0, j0 - box.lo[1], k - box.lo[2]);
      for (uint64_t pos = first; pos < end;) {
        const uint64_t b0 = pos / 4, b1 = std::min((end + 3) / 4, b0 + kChunkBlocks);
        if (blocks + (b1 - b0) > kChunkBlocks) flush();
        const uint64_t stop = std::min(end, 4 * b1);
        pieces[n] = {pos, stop, o};
        firsts[n] = b0, counts[n] = b1 - b0;
        ++n, blocks += b1 - b0;
        o += stop - pos;
        pos = stop;
      }
    }
    flush();
    clipped += slice_clipped;
    if (progress) progress->Add(1);
  });
  if (clipping) {
    clipping->clipped += clipped;
    clipping->voxels += w * h * (box.hi[2] - box.lo[2]);
  }
  return out;
}

void ObjectModel::AddWhiteGraySignal(const ImageKey& key, const VoxelBox& box,
                                     Grid3<uint8_t>& out) const {
  if (!signal_ || key.hypothesis != Hypothesis::kPresent) return;
  const auto& white = static_cast<const WhiteNoise&>(*background_);
  const RandomStream stream = white.StreamFor(key);
  // Inside the signal's support the gray level is quantize(b + s), from the background's word.
  const auto [lo, hi] = Intersection(signal_->Support(extent_), box);
  for (int64_t k = lo[2]; k < hi[2]; ++k)
    for (int64_t j = lo[1]; j < hi[1]; ++j)
      for (int64_t i = lo[0]; i < hi[0]; ++i) {
        const double sig = signal_->ValueAt(i, j, k);
        if (sig == 0.0) continue;
        const uint64_t index = static_cast<uint64_t>(i + extent_.nx * (j + extent_.ny * k));
        out(i - box.lo[0], j - box.lo[1], k - box.lo[2]) =
            QuantizeGray(white.ValueFromWord(stream.WordAt(index)) + sig);
      }
}

Volume ObjectModel::GenerateReference(const ImageKey& key, ProgressReporter* progress) const {
  return GenerateBox(key, {{0, 0, 0}, {extent_.nx, extent_.ny, extent_.nz}}, progress, nullptr);
}

Volume ObjectModel::GenerateBox(const ImageKey& key, const VoxelBox& box,
                                ProgressReporter* progress, Clipping* clipping) const {
  const Extent3 e{box.hi[0] - box.lo[0], box.hi[1] - box.lo[1], box.hi[2] - box.lo[2]};
  if (e != extent_ && voxel_type_ == VoxelType::kUint8) return GrayRegion(key, box, clipping);
  return FinishBox(key, box, BackgroundField(key, box, progress), clipping);
}

void ObjectModel::AddSignalToSlice(const ImageKey& key, const VoxelBox& box, int64_t k,
                                   double* slice) const {
  if (!signal_ || key.hypothesis != Hypothesis::kPresent) return;
  const auto [lo, hi] = Intersection(signal_->Support(extent_), box);
  if (k < lo[2] || k >= hi[2]) return;
  const int64_t w = box.hi[0] - box.lo[0];
  for (int64_t j = lo[1]; j < hi[1]; ++j)
    for (int64_t i = lo[0]; i < hi[0]; ++i)
      slice[(i - box.lo[0]) + w * (j - box.lo[1])] += signal_->ValueAt(i, j, k);
}

Grid3<uint8_t> ObjectModel::GrayRegion(const ImageKey& key, const VoxelBox& box,
                                       Clipping* clipping) const {
  const Extent3 e{box.hi[0] - box.lo[0], box.hi[1] - box.lo[1], box.hi[2] - box.lo[2]};
  const std::unique_ptr<Background::RegionSlices> slices = background_->SlicesOf(key, extent_, box);
  const int64_t per_slice = e.nx * e.ny;
  Grid3<uint8_t> out(e);
  std::atomic<int64_t> clipped{0};
  // FinishBox's operations on each voxel, in its order: background, + signal, + noise, gray.
  ParallelFor(box.lo[2], box.hi[2], [&](int64_t k) {
    std::vector<double> slice(static_cast<size_t>(per_slice));
    slices->Slice(k, slice.data());
    AddSignalToSlice(key, box, k, slice.data());
    imaging_.AddNoiseToSlice(seed_, key, box.lo, e, extent_, k - box.lo[2], slice.data());
    clipped += QuantizeGrayRow(slice.data(), per_slice, out.Slice(k - box.lo[2]));
  });
  if (clipping) clipping->clipped += clipped, clipping->voxels += e.Count();
  return out;
}

Grid3<double> ObjectModel::BackgroundField(const ImageKey& key, const VoxelBox& box,
                                           ProgressReporter* progress) const {
  const Extent3 e{box.hi[0] - box.lo[0], box.hi[1] - box.lo[1], box.hi[2] - box.lo[2]};
  Grid3<double> field(e);
  if (e == extent_)
    background_->Generate(key, field, progress);
  else
    background_->GenerateRegion(key, extent_, box, field);
  field.PlaceIn(box.lo, extent_);
  return field;
}

Volume ObjectModel::FinishBox(const ImageKey& key, const VoxelBox& box, Grid3<double> field,
                              Clipping* clipping) const {
  const Extent3 e{box.hi[0] - box.lo[0], box.hi[1] - box.lo[1], box.hi[2] - box.lo[2]};
  STEREOBS_CHECK(field.extent() == e);
  const bool whole = e == extent_;
  if (signal_ && key.hypothesis == Hypothesis::kPresent) {
    const auto [lo, hi] = Intersection(signal_->Support(extent_), box);
    ParallelFor(lo[2], std::max(lo[2], hi[2]),
                [&](int64_t k) { AddSignalToSlice(key, box, k, field.Slice(k - box.lo[2])); });
  }
  const bool gray = voxel_type_ == VoxelType::kUint8;
  if (whole)
    imaging_.Apply(seed_, key, field);
  else if (!gray)
    imaging_.AddNoise(seed_, key, field);  // GenerateRegion keeps blurred volumes whole
  const int64_t per_slice = e.nx * e.ny;
  if (gray) {
    Grid3<uint8_t> out(e);
    std::atomic<int64_t> clipped{0};
    ParallelFor(0, e.nz, [&](int64_t k) {
      // A region's noise slice by slice, each slice quantized while it is in cache.
      if (!whole) imaging_.AddNoiseToSlice(seed_, key, field, k);
      clipped += QuantizeGrayRow(field.Slice(k), per_slice, out.Slice(k));
    });
    if (clipping) clipping->clipped += clipped, clipping->voxels += e.Count();
    return out;
  }
  Grid3<float> out(e);
  ParallelFor(0, e.nz, [&](int64_t k) {
    const double* in = field.Slice(k);
    float* o = out.Slice(k);
    for (int64_t n = 0; n < per_slice; ++n) o[n] = static_cast<float>(in[n]);
  });
  if (clipping) clipping->voxels += e.Count();
  return out;
}

ObjectModel::RegionBackground ObjectModel::BackgroundOfRegion(const ImageKey& key,
                                                              const VoxelBox& box) const {
  STEREOBS_CHECK(!box.empty());
  RegionBackground b;
  b.key = key;
  b.box = box;
  b.background = background_.get();
  if (UsesGrayFastPath()) {
    b.gray = WhiteGrayBackground(key, box, nullptr, nullptr);
  } else {
    b.whole = imaging_.blur_sigma > 0;  // as GenerateRegion: the blur reads every neighbour
    b.field = BackgroundField(
        key, b.whole ? VoxelBox{{0, 0, 0}, {extent_.nx, extent_.ny, extent_.nz}} : box, nullptr);
  }
  return b;
}

Volume ObjectModel::RegionWithSignal(const RegionBackground& b) const {
  // Only the models of one background, imaging and noise: the signal is all that differs.
  STEREOBS_CHECK(b.background == background_.get());
  const VoxelBox& box = b.box;
  Volume region;
  if (UsesGrayFastPath()) {
    Grid3<uint8_t> gray = b.gray;
    STEREOBS_CHECK(gray.extent() ==
                   (Extent3{box.hi[0] - box.lo[0], box.hi[1] - box.lo[1], box.hi[2] - box.lo[2]}));
    AddWhiteGraySignal(b.key, box, gray);
    region = std::move(gray);
  } else if (b.whole) {
    STEREOBS_CHECK(b.field.extent() == extent_);
    region = std::visit(
        [&](const auto& g) -> Volume { return Crop(g, box); },
        FinishBox(b.key, {{0, 0, 0}, {extent_.nx, extent_.ny, extent_.nz}}, b.field, nullptr));
  } else {
    region = FinishBox(b.key, box, b.field, nullptr);
  }
  std::visit([&](auto& g) { g.PlaceIn(box.lo, extent_); }, region);
  return region;
}

}  // namespace stereobs::object
