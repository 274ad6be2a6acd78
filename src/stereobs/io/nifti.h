// NIfTI-1 volumes (.nii, or .nii.gz compressed), through niftilib. Written with 1-voxel spacing
// and a qform that puts the volume's centre at the origin, so 3D Slicer, ITK-SNAP and nibabel
// show it in the same frame as the renderer. nibabel's get_fdata()[i, j, k] is voxel (i, j, k).
#pragma once

#include <array>

#include <string>

#include "stereobs/core/grid.h"

namespace stereobs::io {

template <typename T>
void WriteNifti(const std::string& path, const Grid3<T>& grid);

// Any scalar datatype, scaled by scl_slope/scl_inter when the header sets them.
Grid3<double> ReadNifti(const std::string& path);
// The voxel spacing the header gives (pixdim 1-3, in its units; 1 where it gives none).
std::array<double, 3> NiftiSpacing(const std::string& path);

}  // namespace stereobs::io
