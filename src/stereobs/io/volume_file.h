// Reading a volume from a file, whatever its format: NIfTI (.nii, .nii.gz), NPY (.npy) or raw
// (headerless little-endian voxels, x fastest, with a given shape and type).
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "stereobs/core/grid.h"

namespace stereobs::io {

enum class VolumeFormat { kAuto, kNifti, kNpy, kRaw };

struct RawLayout {
  std::array<int64_t, 3> shape{};  // nx, ny, nz
  std::string type = "uint8";      // uint8, int16, uint16, float32, float64
};

VolumeFormat ParseVolumeFormat(const std::string& name);  // "auto", "nifti", "npy", "raw"
// The format a file name implies, for kAuto.
VolumeFormat FormatFromPath(const std::string& path);

Grid3<double> ReadVolumeFile(const std::string& path, VolumeFormat format,
                             const RawLayout& raw = {});
Grid3<double> ReadRaw(const std::string& path, const RawLayout& raw);

}  // namespace stereobs::io
