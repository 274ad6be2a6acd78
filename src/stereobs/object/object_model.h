// The object and data stage: from an image key to the volume g of that image.
//
//   ObjectModel model = CreateObjectModel(config);        // object_config.h
//   Volume g = model.Generate({Hypothesis::kPresent, 7});  // image 7 of class H1
//
// g = quantize(H (b + s) + n) with s only under H1. The result is a pure function of
// (seed, hypothesis, index): identical on any thread count, and any image can be made alone.
#pragma once

#include <memory>
#include <string>

#include "stereobs/object/background.h"
#include "stereobs/object/imaging_system.h"
#include "stereobs/object/signal.h"
#include "stereobs/object/volume.h"

namespace stereobs::object {

class ObjectModel {
 public:
  ObjectModel(Extent3 extent, VoxelType voxel_type, uint64_t seed,
              std::shared_ptr<const Background> background, std::shared_ptr<const Signal> signal,
              ImagingSystem imaging);

  // With `progress`, reports one unit per slice (extent().nz in all).
  Volume Generate(const ImageKey& key, ProgressReporter* progress = nullptr) const;
  // The voxels of `box` alone (a volume of the box's extent, placed at box.lo of the whole
  // volume: Grid3::PlaceIn), the same values as those voxels of Generate(key). Only those
  // voxels are computed (of a lumpy background, only the lumps that reach them), except with
  // an imaging blur, which needs the whole volume.
  Volume GenerateRegion(const ImageKey& key, const VoxelBox& box) const;
  // The straightforward computation, always in double precision through the whole chain; the
  // fast path of Generate must equal it bit for bit.
  Volume GenerateReference(const ImageKey& key, ProgressReporter* progress = nullptr) const;

  const Extent3& extent() const { return extent_; }
  VoxelType voxel_type() const { return voxel_type_; }
  const Background& background() const { return *background_; }
  const Signal* signal() const { return signal_.get(); }  // null when there is none
  // The same backgrounds, imaging and noise with another signal: image (h, i) of the copy has
  // the voxels of image (h, i) of this model but for the signal (the estimation task's paired
  // images at other signal parameters).
  ObjectModel WithSignal(std::shared_ptr<const Signal> signal) const {
    return ObjectModel(extent_, voxel_type_, seed_, background_, std::move(signal), imaging_);
  }
  const ImagingSystem& imaging() const { return imaging_; }
  // Voxels whose value fell outside [0, 255] before the 8-bit quantization clipped them, of
  // how many (8-bit volumes; float volumes clip nothing).
  struct Clipping {
    int64_t clipped = 0, voxels = 0;
    double fraction() const {
      return voxels > 0 ? static_cast<double>(clipped) / static_cast<double>(voxels) : 0.0;
    }
    // "1.2 % of the background's voxels fall outside [0, 255] ..." when more than
    // kWarningFraction of them clipped: the gray levels no longer have the background's
    // statistics. Empty otherwise.
    std::string Warning() const;
    static constexpr double kWarningFraction = 0.001;
  };
  // Generate and GenerateRegion, counting the clipped voxels into *clipping.
  Volume Generate(const ImageKey& key, ProgressReporter* progress, Clipping* clipping) const;
  Volume GenerateRegion(const ImageKey& key, const VoxelBox& box, Clipping* clipping) const;

  // Bytes of memory Generate needs at its peak.
  uint64_t PeakBytes() const;

  // The background of one image over a box, made once for several signals: RegionWithSignal
  // of each model made from this one by WithSignal gives that model's GenerateRegion(key, box),
  // bit for bit, without drawing the background again (the estimation task's images at the
  // reference parameters and their finite differences share it).
  struct RegionBackground {
    ImageKey key;
    VoxelBox box;
    const Background* background = nullptr;  // the models that may read it share this one
    Grid3<uint8_t> gray;  // the 8-bit white-noise fast path: the gray levels without signal
    Grid3<double> field;  // otherwise the background's values before the signal and imaging
    bool whole = false;   // field is the whole volume (a blur needs every voxel)
  };
  RegionBackground BackgroundOfRegion(const ImageKey& key, const VoxelBox& box) const;
  Volume RegionWithSignal(const RegionBackground& background) const;

 private:
  bool UsesGrayFastPath() const;
  // The 8-bit white-noise voxels of `box`, by the exact table (the default case): the
  // background's gray levels, then the signal's voxels over them.
  Grid3<uint8_t> GenerateWhiteGray(const ImageKey& key, const VoxelBox& box,
                                   ProgressReporter* progress, Clipping* clipping) const;
  Grid3<uint8_t> WhiteGrayBackground(const ImageKey& key, const VoxelBox& box,
                                     ProgressReporter* progress, Clipping* clipping) const;
  void AddWhiteGraySignal(const ImageKey& key, const VoxelBox& box, Grid3<uint8_t>& out) const;
  // The voxels of `box` through the reference chain (background, signal, imaging, then the
  // voxel type), in double precision: BackgroundField, then FinishBox.
  Volume GenerateBox(const ImageKey& key, const VoxelBox& box, ProgressReporter* progress,
                     Clipping* clipping) const;
  Grid3<double> BackgroundField(const ImageKey& key, const VoxelBox& box,
                                ProgressReporter* progress) const;
  Volume FinishBox(const ImageKey& key, const VoxelBox& box, Grid3<double> field,
                   Clipping* clipping) const;
  // GenerateBox of a region of 8-bit voxels, slice by slice: each slice's background, signal,
  // noise and gray levels while the slice is in cache, without the region's double field.
  Grid3<uint8_t> GrayRegion(const ImageKey& key, const VoxelBox& box, Clipping* clipping) const;
  // The signal's values added to slice k (of the volume) of a region of `box`, held row by row
  // (x fastest); nothing for an absent image or a slice the signal does not reach.
  void AddSignalToSlice(const ImageKey& key, const VoxelBox& box, int64_t k, double* slice) const;

  Extent3 extent_;
  VoxelType voxel_type_;
  uint64_t seed_;
  std::shared_ptr<const Background> background_;
  std::shared_ptr<const Signal> signal_;
  ImagingSystem imaging_;
};

}  // namespace stereobs::object
