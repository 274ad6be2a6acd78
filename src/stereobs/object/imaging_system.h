// The optional imaging system g = H f + n (eq 1): a Gaussian blur PSF and additive white
// Gaussian noise. Both off by default (the paper's setting: g = f).
#pragma once

#include <cstdint>

#include "stereobs/core/grid.h"
#include "stereobs/object/image_key.h"

namespace stereobs::object {

struct ImagingSystem {
  double blur_sigma = 0;    // PSF standard deviation in voxels; 0: no blur
  double noise_stddev = 0;  // standard deviation of n; 0: no noise

  bool IsIdentity() const { return blur_sigma == 0 && noise_stddev == 0; }
  // Blurs, then adds noise drawn from the image's kImagingNoise stream (voxel n takes normal
  // draw n), in place.
  void Apply(uint64_t seed, const ImageKey& key, Grid3<double>& field) const;
  // The noise alone on a region (Grid3::PlaceIn) of the volume: voxel n of the whole volume
  // takes normal draw n, as Apply gives it. For a system without blur, which needs the
  // neighbours of every voxel.
  void AddNoise(uint64_t seed, const ImageKey& key, Grid3<double>& region) const;
  // The same on slice k of the region only (AddNoise is this on every slice): for a caller
  // that processes the region slice by slice while the slice is in cache.
  void AddNoiseToSlice(uint64_t seed, const ImageKey& key, Grid3<double>& region, int64_t k) const;
  // The same on slice k of a region of extent `e` at `origin` in a volume of extent `whole`,
  // held apart from any grid (its e.nx e.ny voxels, x fastest).
  void AddNoiseToSlice(uint64_t seed, const ImageKey& key, const std::array<int64_t, 3>& origin,
                       const Extent3& e, const Extent3& whole, int64_t k, double* slice) const;
};

// Separable convolution with a normalized Gaussian kernel (cut off at 4 sigma), voxels beyond
// the edge taken equal to the edge voxel (clamp to edge).
void GaussianBlur(Grid3<double>& field, double sigma);

}  // namespace stereobs::object
