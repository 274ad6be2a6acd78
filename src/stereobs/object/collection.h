// Real volumes as backgrounds (background known statistically): a collection of volumes, from
// which each image draws one volume, a random sub-volume of the study's size inside it, and
// optionally a random flip, all from the image's own counter-based stream, so that any image
// can be made alone and its draw reproduced. See docs/volumes.md.
//
// Volumes are NIfTI (.nii, .nii.gz; scl_slope applied), NPY, or DICOM series (a directory of
// one series' slices, read with GDCM; RescaleSlope/Intercept applied, so CT is in HU). Each is
// read once, checked and kept in memory (the total is checked against a budget and against
// what this process may use). A window (centre and width, in the files' units) maps values to
// gray levels as a radiologist's viewer does (DICOM PS3.3 C.11.2.1.2). Anisotropic voxels are
// resampled to cubes of the finest spacing (trilinear), or refused.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "stereobs/object/background.h"

namespace stereobs::object {

struct CollectionParams {
  std::string path;                             // a directory, or a glob pattern of files
  std::optional<std::array<double, 2>> window;  // centre, width; none: the values as they are
  bool flip = false;                            // flip x and y, each with probability 1/2
  bool resample = false;                        // anisotropic voxels: resample (else refuse)
  std::string mask_suffix;  // "_mask": volume a.nii.gz has mask a_mask.nii.gz; "": none
  double memory_budget_mib = 4096;
};

struct CollectionVolume {
  std::string file;
  Grid3<double> voxels;                    // after the window
  std::array<double, 3> spacing{1, 1, 1};  // as read, mm
  Grid3<uint8_t> mask;                     // empty: none
};

class CollectionBackground final : public Background {
 public:
  // What an image draws.
  struct Draw {
    size_t volume = 0;
    std::array<int64_t, 3> origin{};  // voxel of the volume at the sub-volume's voxel (0, 0, 0)
    bool flip_x = false, flip_y = false;
  };

  // `extent`: the sub-volume's. `signal_voxel`: where the signal's centre sits in the
  // sub-volume, for a mask (draws whose signal centre falls outside the mask are redrawn).
  CollectionBackground(const CollectionParams& params, uint64_t seed, const Extent3& extent,
                       std::optional<std::array<double, 3>> signal_voxel);

  void Generate(const ImageKey& key, Grid3<double>& field,
                ProgressReporter* progress = nullptr) const override;
  void GenerateRegion(const ImageKey& key, const Extent3& whole, const VoxelBox& box,
                      Grid3<double>& region) const override;
  std::string Name() const override { return "collection"; }
  std::string DrawOf(const ImageKey& key) const override;

  Draw DrawFor(const ImageKey& key) const;
  const std::vector<CollectionVolume>& volumes() const { return volumes_; }
  uint64_t bytes() const;

 private:
  CollectionParams params_;
  uint64_t seed_;
  Extent3 extent_;
  std::optional<std::array<int64_t, 3>> signal_voxel_;
  std::vector<CollectionVolume> volumes_;
};

// The files and series directories a collection path names, sorted: a directory's .nii,
// .nii.gz and .npy files and its subdirectories (DICOM series), or the matches of a glob
// pattern; mask files (with the mask suffix) are left out. An Error naming the path when
// there are none.
std::vector<std::string> CollectionEntries(const std::string& path, const std::string& mask_suffix);

// Voxels of `spacing` (mm) as cubes: as they are when their sides agree within 0.1 %; else
// resampled (trilinear) to cubes of the finest spacing when `resample`, refused otherwise with
// an Error naming `what` and the key `anisotropic_key` that would resample them.
Grid3<double> ToCubicVoxels(Grid3<double> voxels, const std::array<double, 3>& spacing,
                            bool resample, const std::string& what,
                            const std::string& anisotropic_key);
bool IsCubic(const std::array<double, 3>& spacing);

// The DICOM window: gray = ((v - (c - 1/2)) / (w - 1) + 1/2) 255, clipped to [0, 255].
double WindowToGray(double value, double centre, double width);

}  // namespace stereobs::object
