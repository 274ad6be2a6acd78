#include "stereobs/object/object_config.h"

#include <cmath>

#include "stereobs/core/files.h"
#include "stereobs/core/memory.h"
#include "stereobs/io/nifti.h"
#include "stereobs/io/volume_file.h"
#include "stereobs/object/backgrounds.h"
#include "stereobs/object/collection.h"
#include "stereobs/object/signals.h"

namespace stereobs::object {

void AddObjectKeys(Schema& s) {
  s.Int("volume.size", 256,
        "Voxels along each edge of the cubic volume N x N x N; not given with a background "
        "file: the file's size")
      .AtLeast(1)
      .AtMost(4096)
      .Optional();
  s.String("volume.voxel_type", "uint8",
           "Voxels as 8-bit gray levels (clipped to [0, 255] and rounded) or as float32")
      .OneOf({"uint8", "float32"});

  s.String("background.type", "white", "The background b")
      .OneOf({"white", "lumpy", "clustered_lumpy", "file", "collection"});
  // Gray levels are bounded by kMaxGrayLevel: beyond it a float volume's renders and luminance
  // would overflow to infinity (the render sums thousands of voxels, a gamma raises to 10).
  s.Float("background.white.mean", 128.0, "Mean gray level of the white Gaussian noise")
      .AtLeast(-kMaxGrayLevel)
      .AtMost(kMaxGrayLevel);
  s.Float("background.white.stddev", 32.0, "Standard deviation of the white Gaussian noise")
      .AtLeast(0)
      .AtMost(kMaxGrayLevel);

  const LumpyParams lumpy;
  s.Float("background.lumpy.dc", lumpy.dc, "Constant level DC of the lumpy background")
      .AtLeast(-kMaxGrayLevel)
      .AtMost(kMaxGrayLevel);
  s.Float("background.lumpy.density", lumpy.density,
          "Mean number of lumps per 256^3 voxels; a volume of N voxels has Kbar = density N / "
          "256^3 (Poisson)")
      .AtLeast(0)
      .AtMost(1e7);
  s.Renamed("background.lumpy.mean_count",
            "use background.lumpy.density, the mean number of lumps per 256^3 voxels (the same "
            "number for a 256^3 volume), so that the statistics do not change with volume.size");
  s.Float("background.lumpy.amplitude", lumpy.amplitude, "Lump amplitude a")
      .AtLeast(-kMaxGrayLevel)
      .AtMost(kMaxGrayLevel);
  s.Float("background.lumpy.width", lumpy.width, "Lump width s in voxels (Gaussian sigma)")
      .Above(0)
      .AtMost(1000);

  const ClusteredLumpyParams clustered;
  s.Float("background.clustered_lumpy.dc", clustered.dc, "Constant level DC")
      .AtLeast(-kMaxGrayLevel)
      .AtMost(kMaxGrayLevel);
  s.Float("background.clustered_lumpy.amplitude", clustered.amplitude, "Blob amplitude a")
      .AtLeast(-kMaxGrayLevel)
      .AtMost(kMaxGrayLevel);
  s.Float("background.clustered_lumpy.cluster_density", clustered.cluster_density,
          "Mean number of clusters per 256^3 voxels; a volume of N voxels has Kbar = density N / "
          "256^3 (Poisson)")
      .AtLeast(0)
      .AtMost(1e6);
  s.Renamed("background.clustered_lumpy.cluster_count",
            "use background.clustered_lumpy.cluster_density, the mean number of clusters per "
            "256^3 voxels (the same number for a 256^3 volume)");
  s.Float("background.clustered_lumpy.blobs_per_cluster", clustered.blobs_per_cluster,
          "Mean number of blobs per cluster Nbar (Poisson)")
      .AtLeast(0)
      .AtMost(1e5);
  s.Float("background.clustered_lumpy.cluster_spread", clustered.cluster_spread,
          "Standard deviation of blob positions around their cluster centre, voxels")
      .AtLeast(0);
  s.FloatList("background.clustered_lumpy.blob_length",
              {clustered.blob_length[0], clustered.blob_length[1], clustered.blob_length[2]},
              "Semi-axes Lx, Ly, Lz of the blob ellipsoid, voxels")
      .Length(3)
      .Above(0);
  s.Float("background.clustered_lumpy.alpha", clustered.alpha, "Blob profile alpha").Above(0);
  s.Float("background.clustered_lumpy.beta", clustered.beta, "Blob profile exponent beta")
      .Above(0)
      .AtMost(10);
  s.Float("background.clustered_lumpy.cutoff_radius", clustered.cutoff_radius,
          "Blobs are zero beyond this distance from their centre, voxels")
      .Above(0)
      .AtMost(1000);

  s.String("background.file.path", "",
           "Volume file for background.type = \"file\"; relative to the configuration file")
      .Path();
  s.String("background.file.format", "auto", "File format; auto: from the file name")
      .OneOf({"auto", "nifti", "npy", "raw"});
  s.IntList("background.file.raw_shape", {0, 0, 0}, "nx, ny, nz of a raw file")
      .Length(3)
      .AtLeast(0);
  s.String("background.file.raw_type", "uint8", "Voxel type of a raw file (little-endian)")
      .OneOf({"uint8", "int16", "uint16", "float32", "float64"});
  s.String("background.file.anisotropic", "refuse",
           "A NIfTI file whose voxels are not cubes is refused, or resampled (trilinear) to "
           "cubes of its finest spacing, as a collection's volumes are")
      .OneOf({"refuse", "resample"});

  s.String("background.collection.path", "",
           "Collection: a directory of volumes (.nii, .nii.gz, .npy, DICOM series directories) "
           "or a glob pattern, relative to the configuration file; each image draws a "
           "volume.size^3 sub-volume of one of them")
      .Path();
  s.Float("background.collection.window_centre", 40.0,
          "Collection: window centre, in the files' units (HU for CT); with window_width, maps "
          "values to gray levels as a viewer does; not given: the values as they are")
      .Optional();
  s.Float("background.collection.window_width", 400.0,
          "Collection: window width, in the files' units")
      .Above(1)
      .Optional();
  s.Bool("background.collection.flip", false,
         "Collection: flip each sub-volume left-right and up-down, each with probability 1/2");
  s.String("background.collection.anisotropic", "refuse",
           "Collection: volumes whose voxels are not cubes are refused, or resampled (trilinear) "
           "to cubes of their finest spacing")
      .OneOf({"refuse", "resample"});
  s.String("background.collection.mask_suffix", "",
           "Collection: volume a.nii.gz has the mask a<suffix>.nii.gz, and the signal's centre "
           "is kept inside the mask; empty: no mask");
  s.Float("background.collection.memory_budget_mib", 4096,
          "Collection: the most memory its volumes may take once read, MiB")
      .Above(0);

  s.String("signal.type", "sphere", "The signal s added under H1")
      .OneOf({"sphere", "gaussian", "cube", "none"});
  s.Float("signal.amplitude", 8.0, "Signal amplitude A in gray levels")
      .AtLeast(-kMaxGrayLevel)
      .AtMost(kMaxGrayLevel);
  s.Float("signal.size", 4.0, "Sphere radius, Gaussian sigma, or half the cube's edge, voxels")
      .Above(0)
      .AtMost(4096);
  s.Float("signal.depth", 12.0,
          "Distance from the front face of the volume (nearest the viewer) to the signal "
          "centre, voxels");
  s.Float("signal.offset_x", 0.0, "Signal centre right of the volume's central axis, voxels");
  s.Float("signal.offset_y", 0.0, "Signal centre above the volume's central axis, voxels");
  s.String("signal.sampling", "centre",
           "How the sphere and the cube fill voxels: centre (the value at each voxel's centre), "
           "or partial_volume (the fraction of each voxel inside the shape; a signal that moves "
           "continuously, as the estimation task needs); the Gaussian is sampled at centres")
      .OneOf({"centre", "partial_volume"});

  s.Float("imaging.blur_sigma", 0.0,
          "Gaussian PSF of the imaging system H, sigma in voxels; 0: none")
      .AtLeast(0)
      .AtMost(100);
  s.Float("imaging.noise_stddev", 0.0, "Additive Gaussian noise n after H; 0: none")
      .AtLeast(0)
      .AtMost(kMaxGrayLevel);
}

std::shared_ptr<const Signal> CreateSignal(const Config& c, const Extent3& e) {
  const std::string& type = c.GetString("signal.type");
  if (type == "none") return nullptr;
  // World coordinates (core/grid.h): the offsets are world x and y; the depth is measured from
  // the front face, z = -nz/2, which is voxel coordinate -1/2.
  const double depth = c.GetFloat("signal.depth");
  const double ox = c.GetFloat("signal.offset_x"), oy = c.GetFloat("signal.offset_y");
  const double nx = static_cast<double>(e.nx), ny = static_cast<double>(e.ny),
               nz = static_cast<double>(e.nz);
  // With a background file, the volume is the file's: say so, since it may be the file that
  // is wrong (a 1-voxel volume), not the depth.
  const std::string from = c.GetString("background.type") == "file"
                               ? " (the " + std::to_string(e.nx) + " x " + std::to_string(e.ny) +
                                     " x " + std::to_string(e.nz) +
                                     " voxels of background.file.path '" +
                                     c.GetString("background.file.path") + "')"
                               : "";
  if (!(depth > 0 && depth < nz))
    c.Fail("signal.depth", "the signal centre must lie inside the volume" + from +
                               ": depth in (0, " + FormatConfigValue(nz) + ")");
  if (!(std::fabs(ox) < nx / 2))
    c.Fail("signal.offset_x", "the signal centre must lie inside the volume: |offset_x| < " +
                                  FormatConfigValue(nx / 2));
  if (!(std::fabs(oy) < ny / 2))
    c.Fail("signal.offset_y", "the signal centre must lie inside the volume: |offset_y| < " +
                                  FormatConfigValue(ny / 2));
  SignalShape shape;
  shape.centre = {WorldToVoxel(ox, e.nx), WorldToVoxel(oy, e.ny), depth - 0.5};
  shape.amplitude = c.GetFloat("signal.amplitude");
  shape.size = c.GetFloat("signal.size");
  shape.partial_volume = c.GetString("signal.sampling") == "partial_volume";
  if (shape.partial_volume && type == "gaussian")
    c.Fail("signal.sampling",
           "the Gaussian is smooth and sampled at voxel centres; partial_volume is for the "
           "sphere and the cube");
  if (type == "sphere") return std::make_shared<SphereSignal>(shape);
  if (type == "gaussian") return std::make_shared<GaussianSignal>(shape);
  return std::make_shared<CubeSignal>(shape);
}

namespace {

// A file or collection background whose volumes were not read: it has the geometry, and makes
// no image.
class UnreadBackground final : public Background {
 public:
  explicit UnreadBackground(std::string name) : name_(std::move(name)) {}
  void Generate(const ImageKey&, Grid3<double>&, ProgressReporter*) const override {
    throw Error("the " + name_ + " background's volumes were not read in this process");
  }
  std::string Name() const override { return name_; }

 private:
  std::string name_;
};

}  // namespace

ObjectModel CreateObjectModel(const Config& c, const Randomness& randomness,
                              const ImageData& data) {
  const uint64_t seed = randomness.seed;
  const std::string& type = c.GetString("background.type");
  c.RequireOnlySelectedTable("background", "background.type");
  const int64_t n = c.GetInt("volume.size");
  Extent3 extent{n, n, n};
  const VoxelType voxel_type =
      c.GetString("volume.voxel_type") == "uint8" ? VoxelType::kUint8 : VoxelType::kFloat32;
  if (randomness.engine == RandomEngine::kMt19937 && type != "white")
    c.Fail("background.type",
           "the Mersenne Twister (study.rng = \"mt19937\") makes white noise only; use "
           "study.rng = \"philox\" or background.type = \"white\"");

  std::shared_ptr<const Background> background;
  if (!data.read && (type == "collection" || type == "file")) {
    if (data.extent) extent = *data.extent;
    background = std::make_shared<UnreadBackground>(type);
  } else if (type == "white") {
    background = std::make_shared<WhiteNoise>(c.GetFloat("background.white.mean"),
                                              c.GetFloat("background.white.stddev"), seed,
                                              randomness.engine);
  } else if (type == "lumpy") {
    LumpyParams p;
    p.dc = c.GetFloat("background.lumpy.dc");
    p.density = c.GetFloat("background.lumpy.density");
    p.amplitude = c.GetFloat("background.lumpy.amplitude");
    p.width = c.GetFloat("background.lumpy.width");
    background = std::make_shared<LumpyBackground>(p, seed);
  } else if (type == "clustered_lumpy") {
    ClusteredLumpyParams p;
    const std::string k = "background.clustered_lumpy.";
    p.dc = c.GetFloat(k + "dc");
    p.amplitude = c.GetFloat(k + "amplitude");
    p.cluster_density = c.GetFloat(k + "cluster_density");
    p.blobs_per_cluster = c.GetFloat(k + "blobs_per_cluster");
    p.cluster_spread = c.GetFloat(k + "cluster_spread");
    const auto& L = c.GetFloatList(k + "blob_length");
    p.blob_length = {L[0], L[1], L[2]};
    p.alpha = c.GetFloat(k + "alpha");
    p.beta = c.GetFloat(k + "beta");
    p.cutoff_radius = c.GetFloat(k + "cutoff_radius");
    background = std::make_shared<ClusteredLumpyBackground>(p, seed);
  } else if (type == "collection") {
    CollectionParams p;
    const std::string k = "background.collection.";
    p.path = c.GetString(k + "path");
    if (p.path.empty())
      c.Fail(k + "path", "background.type = \"collection\" needs a directory or a glob pattern");
    const bool centre = !c.IsDefault(k + "window_centre"), width = !c.IsDefault(k + "window_width");
    if (centre != width)
      c.Fail(centre ? k + "window_centre" : k + "window_width",
             "give both window_centre and window_width, or neither");
    if (centre)
      p.window =
          std::array<double, 2>{c.GetFloat(k + "window_centre"), c.GetFloat(k + "window_width")};
    p.flip = c.GetBool(k + "flip");
    p.resample = c.GetString(k + "anisotropic") == "resample";
    p.mask_suffix = c.GetString(k + "mask_suffix");
    p.memory_budget_mib = c.GetFloat(k + "memory_budget_mib");
    std::optional<std::array<double, 3>> signal_voxel;
    if (const auto s = CreateSignal(c, extent)) signal_voxel = s->Centre();
    try {
      background = std::make_shared<CollectionBackground>(p, seed, extent, signal_voxel);
    } catch (const Error& e) {
      c.Fail(k + "path", e.what());
    }
  } else {
    const std::string& path = c.GetString("background.file.path");
    if (path.empty())
      c.Fail("background.file.path", "background.type = \"file\" needs the path of a volume");
    try {
      RequireRegularFile(path, "volume file");
    } catch (const Error& e) {
      c.Fail("background.file.path", e.what());
    }
    io::RawLayout raw;
    const auto& shape = c.GetIntList("background.file.raw_shape");
    raw.shape = {shape[0], shape[1], shape[2]};
    raw.type = c.GetString("background.file.raw_type");
    Grid3<double> volume;
    try {
      const io::VolumeFormat format = io::ParseVolumeFormat(c.GetString("background.file.format"));
      volume = io::ReadVolumeFile(path, format, raw);
      // NIfTI records its voxels' spacing: voxels that are not cubes are resampled or refused,
      // as a collection does (the renderer's voxels are cubes).
      if ((format == io::VolumeFormat::kAuto ? io::FormatFromPath(path) : format) ==
          io::VolumeFormat::kNifti)
        volume = ToCubicVoxels(std::move(volume), io::NiftiSpacing(path),
                               c.GetString("background.file.anisotropic") == "resample", path,
                               "background.file.anisotropic");
    } catch (const Error& e) {
      c.Fail("background.file.path", e.what());
    }
    const Extent3 file_extent = volume.extent();
    if (!c.IsDefault("volume.size") &&
        !(file_extent.nx == n && file_extent.ny == n && file_extent.nz == n))
      c.Fail("volume.size", "the background file is " + std::to_string(file_extent.nx) + " x " +
                                std::to_string(file_extent.ny) + " x " +
                                std::to_string(file_extent.nz) +
                                "; leave volume.size unset to take the file's size");
    extent = file_extent;
    background = std::make_shared<FileBackground>(std::move(volume), path);
  }

  ImagingSystem imaging;
  imaging.blur_sigma = c.GetFloat("imaging.blur_sigma");
  // A kernel narrower than this is a delta that 1 / sigma^2 would overflow.
  if (imaging.blur_sigma > 0 && imaging.blur_sigma < 1e-3)
    c.Fail("imaging.blur_sigma", "must be 0 (no blur) or at least 0.001 voxels");
  imaging.noise_stddev = c.GetFloat("imaging.noise_stddev");

  ObjectModel model(extent, voxel_type, seed, std::move(background), CreateSignal(c, extent),
                    imaging);
  try {
    RequireMemory(model.PeakBytes(), "one volume", "choose a smaller size");
  } catch (const Error& e) {
    c.Fail("volume.size", e.what());
  }
  return model;
}

}  // namespace stereobs::object
