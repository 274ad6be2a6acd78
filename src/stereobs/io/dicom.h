// Reading a DICOM series (one directory of single-frame images of one series) with GDCM, as a
// volume in the file's units (stored values times RescaleSlope plus RescaleIntercept: HU for
// CT) with its voxel spacing.
//
// Voxel (i, j, k): i the column, j the row counted from the bottom (so that the image's top is
// up, as a viewer shows it), k the slice, in increasing position along the slices' normal
// (row direction x column direction). Every file must belong to the same series and have the
// same size, orientation and pixel spacing, the slices must be equally spaced (no slice
// missing), and each problem is an Error naming the file.
#pragma once

#include <array>
#include <string>

#include "stereobs/core/grid.h"

namespace stereobs::io {

struct SpacedVolume {
  Grid3<double> voxels;
  std::array<double, 3> spacing{1, 1, 1};  // mm between voxel centres along i, j, k
};

SpacedVolume ReadDicomSeries(const std::string& directory);

}  // namespace stereobs::io
