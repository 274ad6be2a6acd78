#include "stereobs/object/collection.h"

#include <glob.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "stereobs/core/check.h"
#include "stereobs/core/error.h"
#include "stereobs/core/memory.h"
#include "stereobs/core/parallel.h"
#include "stereobs/core/random.h"
#include "stereobs/io/dicom.h"
#include "stereobs/io/nifti.h"
#include "stereobs/io/volume_file.h"

namespace stereobs::object {
namespace {

namespace fs = std::filesystem;

constexpr int kMaskTries = 1000;

bool EndsWith(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

// "a.nii.gz" -> ("a", ".nii.gz").
std::pair<std::string, std::string> SplitExtension(const std::string& path) {
  for (const char* ext : {".nii.gz", ".nii", ".npy"})
    if (EndsWith(path, ext)) return {path.substr(0, path.size() - std::strlen(ext)), ext};
  return {path, ""};
}

bool IsVolumeFile(const std::string& path) { return !SplitExtension(path).second.empty(); }

bool IsMask(const std::string& path, const std::string& suffix) {
  return !suffix.empty() && EndsWith(SplitExtension(path).first, suffix);
}

io::SpacedVolume ReadEntry(const std::string& entry) {
  std::error_code ec;
  if (fs::is_directory(entry, ec)) return io::ReadDicomSeries(entry);
  io::SpacedVolume v;
  v.voxels = io::ReadVolumeFile(entry, io::VolumeFormat::kAuto);
  if (io::FormatFromPath(entry) == io::VolumeFormat::kNifti) v.spacing = io::NiftiSpacing(entry);
  return v;
}

// Trilinear resampling to cubes of side `side` (mm), from voxels of `spacing`.
Grid3<double> ResampleToCubes(const Grid3<double>& g, const std::array<double, 3>& spacing,
                              double side, const std::string& what) {
  const Extent3 e = g.extent();
  const std::array<int64_t, 3> n{e.nx, e.ny, e.nz};
  std::array<int64_t, 3> m{};
  double voxels = 1;
  for (int a = 0; a < 3; ++a) {
    const double along = std::floor(static_cast<double>(n[a] - 1) * spacing[a] / side + 1e-9) + 1;
    voxels *= along;
    m[a] = along < 1e12 ? static_cast<int64_t>(along) : int64_t{1} << 40;
  }
  // The cubes' count from the header's spacing, checked before anything is allocated: a
  // spacing of 0.001 x 1 x 1000 mm asks for a million times the voxels.
  if (!(voxels <= 1e12))
    throw Error(what + ": resampled to cubes of " + std::to_string(side) +
                " mm it would have more than 10^12 voxels");
  RequireMemory(static_cast<uint64_t>(voxels) * sizeof(double),
                what + " resampled to cubes of its finest spacing",
                "use volumes with voxels nearer cubes, or anisotropic = \"refuse\"");
  Grid3<double> out(Extent3{m[0], m[1], m[2]});
  ParallelFor(0, m[2], [&](int64_t k) {
    for (int64_t j = 0; j < m[1]; ++j)
      for (int64_t i = 0; i < m[0]; ++i) {
        const std::array<int64_t, 3> p{i, j, k};
        std::array<int64_t, 3> lo{};
        std::array<double, 3> t{};
        for (int a = 0; a < 3; ++a) {
          const double x = static_cast<double>(p[a]) * side / spacing[a];
          lo[a] = std::min<int64_t>(static_cast<int64_t>(std::floor(x)), n[a] - 1);
          t[a] = x - static_cast<double>(lo[a]);
        }
        auto at = [&](int di, int dj, int dk) {
          return g(std::min(lo[0] + di, n[0] - 1), std::min(lo[1] + dj, n[1] - 1),
                   std::min(lo[2] + dk, n[2] - 1));
        };
        auto lerp = [](double a, double b, double s) { return a + s * (b - a); };
        const double c00 = lerp(at(0, 0, 0), at(1, 0, 0), t[0]);
        const double c10 = lerp(at(0, 1, 0), at(1, 1, 0), t[0]);
        const double c01 = lerp(at(0, 0, 1), at(1, 0, 1), t[0]);
        const double c11 = lerp(at(0, 1, 1), at(1, 1, 1), t[0]);
        out(i, j, k) = lerp(lerp(c00, c10, t[1]), lerp(c01, c11, t[1]), t[2]);
      }
  });
  return out;
}

std::string ExtentText(const Extent3& e) {
  return std::to_string(e.nx) + " x " + std::to_string(e.ny) + " x " + std::to_string(e.nz);
}

}  // namespace

double WindowToGray(double value, double centre, double width) {
  const double y = ((value - (centre - 0.5)) / (width - 1) + 0.5) * 255.0;
  return std::clamp(y, 0.0, 255.0);
}

std::vector<std::string> CollectionEntries(const std::string& path,
                                           const std::string& mask_suffix) {
  std::vector<std::string> entries;
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    for (const auto& entry : fs::directory_iterator(path, ec)) {
      const std::string p = entry.path().string();
      if (entry.is_directory(ec) || (IsVolumeFile(p) && !IsMask(p, mask_suffix)))
        entries.push_back(p);
    }
    if (ec) throw Error(path + ": cannot be listed: " + ec.message());
  } else {
    glob_t matches{};
    const int status = glob(path.c_str(), 0, nullptr, &matches);
    if (status == 0)
      for (size_t i = 0; i < matches.gl_pathc; ++i) {
        const std::string p = matches.gl_pathv[i];
        if (!IsMask(p, mask_suffix)) entries.push_back(p);
      }
    globfree(&matches);
  }
  std::sort(entries.begin(), entries.end());
  if (entries.empty())
    throw Error("'" + path +
                "' names no volume: give a directory of .nii, .nii.gz or .npy files and DICOM "
                "series directories, or a glob pattern such as data/*.nii.gz");
  return entries;
}

bool IsCubic(const std::array<double, 3>& spacing) {
  const double finest = *std::min_element(spacing.begin(), spacing.end());
  const double coarsest = *std::max_element(spacing.begin(), spacing.end());
  return coarsest <= finest * 1.001;
}

Grid3<double> ToCubicVoxels(Grid3<double> voxels, const std::array<double, 3>& spacing,
                            bool resample, const std::string& what,
                            const std::string& anisotropic_key) {
  if (IsCubic(spacing)) return voxels;
  char text[96];
  std::snprintf(text, sizeof text, "%.4g x %.4g x %.4g", spacing[0], spacing[1], spacing[2]);
  if (!resample)
    throw Error(what + ": its voxels are " + text + " mm, not cubes; set " + anisotropic_key +
                " = \"resample\" to resample them to cubes of the finest spacing");
  return ResampleToCubes(voxels, spacing, *std::min_element(spacing.begin(), spacing.end()), what);
}

CollectionBackground::CollectionBackground(const CollectionParams& params, uint64_t seed,
                                           const Extent3& extent,
                                           std::optional<std::array<double, 3>> signal_voxel)
    : params_(params), seed_(seed), extent_(extent) {
  if (signal_voxel)
    signal_voxel_ =
        std::array<int64_t, 3>{std::llround((*signal_voxel)[0]), std::llround((*signal_voxel)[1]),
                               std::llround((*signal_voxel)[2])};
  const double budget = params.memory_budget_mib * 1024 * 1024;
  uint64_t total = 0;
  for (const std::string& entry : CollectionEntries(params.path, params.mask_suffix)) {
    io::SpacedVolume read = ReadEntry(entry);
    CollectionVolume v;
    v.file = entry;
    v.spacing = read.spacing;
    const double finest = *std::min_element(read.spacing.begin(), read.spacing.end());
    const bool cubes = IsCubic(read.spacing);
    v.voxels = ToCubicVoxels(std::move(read.voxels), read.spacing, params.resample, entry,
                             "background.collection.anisotropic");
    if (params.window) {
      const auto [c, w] = *params.window;
      for (int64_t n = 0; n < v.voxels.size(); ++n) v.voxels[n] = WindowToGray(v.voxels[n], c, w);
    }
    const Extent3 e = v.voxels.extent();
    if (e.nx < extent.nx || e.ny < extent.ny || e.nz < extent.nz)
      throw Error(entry + ": " + ExtentText(e) + " voxels" + (cubes ? "" : " after resampling") +
                  ", smaller than the " + ExtentText(extent) +
                  " sub-volumes each image draws (volume.size)");
    if (!params.mask_suffix.empty()) {
      const auto [stem, ext] = SplitExtension(entry);
      const std::string mask_path = stem + params.mask_suffix + (ext.empty() ? ".nii.gz" : ext);
      Grid3<double> mask = io::ReadVolumeFile(mask_path, io::VolumeFormat::kAuto);
      if (!cubes) mask = ResampleToCubes(mask, read.spacing, finest, mask_path);
      if (!(mask.extent() == e))
        throw Error(mask_path + ": " + ExtentText(mask.extent()) + " voxels, its volume " + entry +
                    " " + ExtentText(e));
      v.mask = Grid3<uint8_t>(e);
      for (int64_t n = 0; n < mask.size(); ++n) v.mask[n] = mask[n] > 0.5;
    }
    total += static_cast<uint64_t>(v.voxels.size()) * sizeof(double) +
             static_cast<uint64_t>(v.mask.size());
    if (static_cast<double>(total) > budget)
      throw Error("the collection needs more than background.collection.memory_budget_mib = " +
                  std::to_string(static_cast<int64_t>(params.memory_budget_mib)) + " MiB by " +
                  entry + "; raise the budget or use fewer or smaller volumes");
    volumes_.push_back(std::move(v));
  }
  RequireMemory(total, "the collection's volumes", "use fewer or smaller volumes");
}

uint64_t CollectionBackground::bytes() const {
  uint64_t total = 0;
  for (const CollectionVolume& v : volumes_)
    total += static_cast<uint64_t>(v.voxels.size()) * sizeof(double) +
             static_cast<uint64_t>(v.mask.size());
  return total;
}

CollectionBackground::Draw CollectionBackground::DrawFor(const ImageKey& key) const {
  CounterRng rng(
      RandomStream{seed_, Stream::kCollection, static_cast<uint32_t>(key.hypothesis), key.index});
  const std::array<int64_t, 3> sub{extent_.nx, extent_.ny, extent_.nz};
  for (int attempt = 0; attempt < kMaskTries; ++attempt) {
    Draw d;
    d.volume = std::min(volumes_.size() - 1,
                        static_cast<size_t>(rng.Uniform() * static_cast<double>(volumes_.size())));
    const CollectionVolume& v = volumes_[d.volume];
    const Extent3 e = v.voxels.extent();
    const std::array<int64_t, 3> n{e.nx, e.ny, e.nz};
    for (int a = 0; a < 3; ++a) {
      const int64_t choices = n[a] - sub[a] + 1;
      d.origin[a] = std::min<int64_t>(
          choices - 1, static_cast<int64_t>(rng.Uniform() * static_cast<double>(choices)));
    }
    if (params_.flip) {
      d.flip_x = rng.Uniform() < 0.5;
      d.flip_y = rng.Uniform() < 0.5;
    }
    if (v.mask.size() == 0 || !signal_voxel_) return d;
    const auto& s = *signal_voxel_;
    const int64_t x = d.origin[0] + (d.flip_x ? sub[0] - 1 - s[0] : s[0]);
    const int64_t y = d.origin[1] + (d.flip_y ? sub[1] - 1 - s[1] : s[1]);
    const int64_t z = d.origin[2] + s[2];
    if (v.mask(x, y, z)) return d;
  }
  throw Error("image " + std::to_string(key.index) + " of class " +
              std::string(HypothesisName(key.hypothesis)) + ": " + std::to_string(kMaskTries) +
              " sub-volumes drawn and none puts the signal's centre inside its volume's mask; "
              "check the masks (background.collection.mask_suffix) or the signal's position");
}

std::string CollectionBackground::DrawOf(const ImageKey& key) const {
  const Draw d = DrawFor(key);
  const CollectionVolume& v = volumes_[d.volume];
  char spacing[96];
  std::snprintf(spacing, sizeof spacing, " spacing_mm %.6g %.6g %.6g", v.spacing[0], v.spacing[1],
                v.spacing[2]);
  return v.file + " origin " + std::to_string(d.origin[0]) + " " + std::to_string(d.origin[1]) +
         " " + std::to_string(d.origin[2]) + " flip_x " + std::to_string(d.flip_x) + " flip_y " +
         std::to_string(d.flip_y) + spacing;
}

void CollectionBackground::Generate(const ImageKey& key, Grid3<double>& field,
                                    ProgressReporter* progress) const {
  STEREOBS_CHECK(field.extent() == extent_);
  GenerateRegion(key, extent_, {{0, 0, 0}, {extent_.nx, extent_.ny, extent_.nz}}, field);
  if (progress) progress->Add(extent_.nz);
}

void CollectionBackground::GenerateRegion(const ImageKey& key, const Extent3& whole,
                                          const VoxelBox& box, Grid3<double>& region) const {
  STEREOBS_CHECK(whole == extent_);
  const Draw d = DrawFor(key);
  const Grid3<double>& v = volumes_[d.volume].voxels;
  ParallelFor(box.lo[2], box.hi[2], [&](int64_t k) {
    for (int64_t j = box.lo[1]; j < box.hi[1]; ++j) {
      const int64_t y = d.origin[1] + (d.flip_y ? extent_.ny - 1 - j : j);
      double* out = &region(0, j - box.lo[1], k - box.lo[2]);
      for (int64_t i = box.lo[0]; i < box.hi[0]; ++i)
        out[i - box.lo[0]] =
            v(d.origin[0] + (d.flip_x ? extent_.nx - 1 - i : i), y, d.origin[2] + k);
    }
  });
}

}  // namespace stereobs::object
