#include "stereobs/io/volume_file.h"

#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <vector>

#include "stereobs/core/error.h"
#include "stereobs/core/files.h"
#include "stereobs/io/nifti.h"
#include "stereobs/io/npy.h"

namespace stereobs::io {

static_assert(std::endian::native == std::endian::little,
              "the file readers assume a little-endian machine");

namespace {
bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

template <typename T>
void ConvertRaw(const std::vector<char>& bytes, Grid3<double>& out) {
  for (int64_t n = 0; n < out.size(); ++n) {
    T v;
    std::memcpy(&v, bytes.data() + n * static_cast<int64_t>(sizeof(T)), sizeof(T));
    out[n] = static_cast<double>(v);
  }
}
}  // namespace

VolumeFormat ParseVolumeFormat(const std::string& name) {
  if (name == "auto") return VolumeFormat::kAuto;
  if (name == "nifti") return VolumeFormat::kNifti;
  if (name == "npy") return VolumeFormat::kNpy;
  if (name == "raw") return VolumeFormat::kRaw;
  throw Error("unknown volume format '" + name + "' (valid: auto, nifti, npy, raw)");
}

VolumeFormat FormatFromPath(const std::string& path) {
  if (EndsWith(path, ".nii") || EndsWith(path, ".nii.gz")) return VolumeFormat::kNifti;
  if (EndsWith(path, ".npy")) return VolumeFormat::kNpy;
  if (EndsWith(path, ".raw") || EndsWith(path, ".bin")) return VolumeFormat::kRaw;
  throw Error("cannot tell the format of '" + path +
              "' from its name (.nii, .nii.gz, .npy, .raw); set background.file.format");
}

Grid3<double> ReadRaw(const std::string& path, const RawLayout& raw) {
  for (int64_t s : raw.shape)
    if (s <= 0) throw Error(path + ": a raw volume needs its shape, three sizes above 0");
  int element = 0;
  if (raw.type == "uint8")
    element = 1;
  else if (raw.type == "int16" || raw.type == "uint16")
    element = 2;
  else if (raw.type == "float32")
    element = 4;
  else if (raw.type == "float64")
    element = 8;
  else
    throw Error("unknown raw voxel type '" + raw.type +
                "' (valid: uint8, int16, uint16, float32, float64)");
  const Extent3 e{raw.shape[0], raw.shape[1], raw.shape[2]};
  uint64_t expected = static_cast<uint64_t>(element);
  for (int64_t s : raw.shape)
    if (__builtin_mul_overflow(expected, static_cast<uint64_t>(s), &expected))
      throw Error(path + ": a raw volume of " + std::to_string(e.nx) + " x " +
                  std::to_string(e.ny) + " x " + std::to_string(e.nz) + " is too large");
  const uint64_t actual = RequireRegularFile(path, "raw volume file");
  if (actual != expected)
    throw Error(path + ": has " + std::to_string(actual) + " bytes, but a " + raw.type +
                " volume of " + std::to_string(e.nx) + " x " + std::to_string(e.ny) + " x " +
                std::to_string(e.nz) + " needs " + std::to_string(expected));
  std::vector<char> bytes(expected);
  std::ifstream in(path, std::ios::binary);
  if (!in.read(bytes.data(), static_cast<std::streamsize>(expected)))
    throw Error("error reading '" + path + "'");
  Grid3<double> out(e);
  if (raw.type == "uint8")
    ConvertRaw<uint8_t>(bytes, out);
  else if (raw.type == "int16")
    ConvertRaw<int16_t>(bytes, out);
  else if (raw.type == "uint16")
    ConvertRaw<uint16_t>(bytes, out);
  else if (raw.type == "float32")
    ConvertRaw<float>(bytes, out);
  else
    ConvertRaw<double>(bytes, out);
  return out;
}

namespace {

Grid3<double> ReadAnyVolume(const std::string& path, VolumeFormat format, const RawLayout& raw) {
  switch (format) {
    case VolumeFormat::kNifti:
      return ReadNifti(path);
    case VolumeFormat::kNpy: {
      const NpyArray a = ReadNpy(path);
      if (a.shape.size() != 3)
        throw Error(path + ": a 3D array is needed, the file has " +
                    std::to_string(a.shape.size()) + " dimensions");
      // NPY shape is (nz, ny, nx), C order: x fastest, as our grids.
      Grid3<double> out(Extent3{a.shape[2], a.shape[1], a.shape[0]});
      const std::vector<double> values = a.ToDoubles();
      std::copy(values.begin(), values.end(), out.data());
      return out;
    }
    case VolumeFormat::kRaw:
      return ReadRaw(path, raw);
    case VolumeFormat::kAuto:
      break;
  }
  throw Error("unreachable volume format");
}

}  // namespace

Grid3<double> ReadVolumeFile(const std::string& path, VolumeFormat format, const RawLayout& raw) {
  RequireRegularFile(path, "volume file");
  if (format == VolumeFormat::kAuto) format = FormatFromPath(path);
  Grid3<double> volume = ReadAnyVolume(path, format, raw);
  const Extent3 e = volume.extent();
  if (e.Count() == 0) throw Error(path + ": the volume has no voxels");
  for (int64_t n = 0; n < volume.size(); ++n)
    if (!std::isfinite(volume[n])) {
      const int64_t i = n % e.nx, j = (n / e.nx) % e.ny, k = n / (e.nx * e.ny);
      throw Error(path + ": voxel (" + std::to_string(i) + ", " + std::to_string(j) + ", " +
                  std::to_string(k) + ") is " + (std::isnan(volume[n]) ? "NaN" : "infinite") +
                  "; every voxel must be a finite number");
    }
  for (int64_t n = 0; n < volume.size(); ++n)
    if (std::fabs(volume[n]) > kMaxGrayLevel) {
      const int64_t i = n % e.nx, j = (n / e.nx) % e.ny, k = n / (e.nx * e.ny);
      char value[32];
      std::snprintf(value, sizeof value, "%.3g", volume[n]);
      throw Error(path + ": voxel (" + std::to_string(i) + ", " + std::to_string(j) + ", " +
                  std::to_string(k) + ") is " + value +
                  ", beyond the 1e15 in magnitude that a render keeps finite; rescale the volume");
    }
  return volume;
}

}  // namespace stereobs::io
