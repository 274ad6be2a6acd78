// A background b: the random (or given) object into which a signal is placed (eq 5-6).
#pragma once

#include <memory>
#include <string>

#include "stereobs/core/grid.h"
#include "stereobs/core/progress.h"
#include "stereobs/object/image_key.h"
#include "stereobs/object/signal.h"

namespace stereobs::object {

class Background {
 public:
  virtual ~Background() = default;
  // Writes the background of one image into `field`, whose extent is the volume's. The result is
  // a pure function of the key (and the seed the background was made with). Reports one unit of
  // progress per slice when `progress` is given.
  virtual void Generate(const ImageKey& key, Grid3<double>& field,
                        ProgressReporter* progress = nullptr) const = 0;
  // The voxels of `box` alone, of a volume of extent `whole`, into `region` (the box's
  // extent): the same values, bit for bit, as those voxels of Generate. This default generates
  // the whole volume and copies the box; backgrounds that can compute a box alone override it.
  virtual void GenerateRegion(const ImageKey& key, const Extent3& whole, const VoxelBox& box,
                              Grid3<double>& region) const;
  // GenerateRegion slice by slice, for a caller that finishes each slice while it is in
  // cache: Slice(k, out) writes slice k of the box (box.lo[2] <= k < box.hi[2]: its voxels row
  // by row, x fastest) into `out`, the same bits as that slice of GenerateRegion, and may run
  // on several threads at once. This default generates the region whole first; backgrounds
  // that compute a slice alone override it.
  class RegionSlices {
   public:
    virtual ~RegionSlices() = default;
    virtual void Slice(int64_t k, double* out) const = 0;
  };
  virtual std::unique_ptr<RegionSlices> SlicesOf(const ImageKey& key, const Extent3& whole,
                                                 const VoxelBox& box) const;
  virtual std::string Name() const = 0;
  // What the image drew beyond its random stream's voxels, to record it ("file.nii.gz origin
  // 12 3 40 flip_x 1 flip_y 0" for a collection); empty for backgrounds that draw nothing else.
  virtual std::string DrawOf(const ImageKey& key) const {
    (void)key;
    return "";
  }
};

}  // namespace stereobs::object
