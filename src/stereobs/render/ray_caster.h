// The ray caster: S_g, from a volume to an image per eye.
//
// Each pixel's ray is clipped to the volume's box; samples lie at the midpoints of fixed steps
// from the entry point, t = enter + (m + 1/2) step for every m with (m + 1/2) step < chord, and
// are read with trilinear (or nearest) interpolation and clamp-to-edge, as a GPU reads a 3D
// texture. Front-to-back compositing with the transfer function (c, alpha):
//   C += (1 - A) alpha c;   A += (1 - A) alpha;   black background,
// stopped early once the remaining transmittance 1 - A falls below `termination`.
//
//   RayCaster caster(settings, std::make_shared<PaperTransfer>(0.05f));
//   StereoPair pair = caster.RenderStereo(volume, rig);
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

#include "stereobs/core/image.h"
#include "stereobs/object/signal.h"
#include "stereobs/object/volume.h"
#include "stereobs/render/camera.h"
#include "stereobs/render/transfer_function.h"
#include "stereobs/render/transfer_functions.h"
#include "stereobs/render/volume_sampler.h"

namespace stereobs::render {

enum class CompositeMode {
  kFrontToBack,  // alpha compositing (the paper's)
  kMaximum,      // maximum intensity projection: the largest color c(v) along the ray
  kXray,         // sum of v step along the ray: a linear function of the voxels
};
enum class Sampling { kTrilinear, kNearest };

CompositeMode ParseCompositeMode(const std::string& name);  // "composite", "mip", "xray"
std::string CompositeModeName(CompositeMode mode);

struct RenderSettings {
  double step = 0.25;  // voxels
  Sampling sampling = Sampling::kTrilinear;
  CompositeMode mode = CompositeMode::kFrontToBack;
  double termination = 1e-6;  // remaining transmittance; 0: never stop early
  bool simd = true;           // SIMD packets where they apply (packet_caster.h); false: scalar only
};

// Named counters of the work done.
struct RenderCounters {
  int64_t rays = 0;           // rays cast
  int64_t rays_hit = 0;       // rays that met the volume
  int64_t samples = 0;        // samples taken
  int64_t samples_saved = 0;  // samples skipped by early ray termination

  RenderCounters& operator+=(const RenderCounters& o);
};

// Columns [x0, x0 + width) and rows [y0, y0 + height) of a camera's image.
struct PixelWindow {
  int64_t x0 = 0, y0 = 0, width = 0, height = 0;
};

// Each image knows its place in the eye's frame (Image::PlaceIn) when it is a window of it.
struct StereoPair {
  Image<float> left, right;
};

// How the caster marches its rays, chosen once from its settings and transfer function.
enum class RenderKernel {
  kPackets,     // SIMD packets (packet_caster.h) on 8-bit volumes, the gray ramp inline; other
                // volumes take kRampScalar
  kRampScalar,  // one ray at a time, the gray ramp inline
  kGeneric,     // one ray at a time through the transfer function's virtual call
};

class RayCaster {
 public:
  // Longest allowed ray, in samples; configurations needing more are refused.
  static constexpr int64_t kMaxSamplesPerRay = int64_t{1} << 20;

  RayCaster(RenderSettings settings, std::shared_ptr<const TransferFunction> transfer);

  // The images are placed in the camera's frame (a window of it when given one).
  Image<float> Render(const object::Volume& volume, const Camera& camera,
                      RenderCounters* counters = nullptr) const;
  Image<float> Render(const object::Volume& volume, const Camera& camera, const PixelWindow& window,
                      RenderCounters* counters = nullptr) const;
  // The same on a volume padded once for several renders.
  Image<float> Render(const PaddedVolume& volume, const Camera& camera, const PixelWindow& window,
                      RenderCounters* counters = nullptr) const;
  // Both eyes by the rig's method; for parallel + trim, delta must be a whole number of pixels.
  StereoPair RenderStereo(const object::Volume& volume, const StereoRig& rig,
                          RenderCounters* counters = nullptr) const;
  // The same pixel window of both eyes' final images (after the trim, for parallel + trim).
  StereoPair RenderStereo(const PaddedVolume& volume, const StereoRig& rig,
                          const PixelWindow& window, RenderCounters* counters = nullptr) const;
  // Each eye over its own window of the final frame: {left, right}.
  StereoPair RenderStereoWindows(const PaddedVolume& volume, const StereoRig& rig,
                                 const std::array<PixelWindow, 2>& windows,
                                 RenderCounters* counters = nullptr) const;
  // The voxels the rays of `window` (both eyes, the rig's method) can read, with a voxel to
  // spare: a region generated and padded alone (PadRegion) renders those pixels exactly as the
  // whole volume does.
  object::VoxelBox Footprint(const StereoRig& rig, const PixelWindow& window,
                             const Extent3& volume_extent) const;
  // Per eye, the smallest window within `window` that holds every pixel whose ray may read a
  // voxel of `box` (with a voxel to spare): the pixels outside it render the same whatever
  // those voxels hold. An empty window (width 0) when no ray reaches the box.
  std::array<PixelWindow, 2> WindowsReading(const StereoRig& rig, const PixelWindow& window,
                                            const object::VoxelBox& box,
                                            const Extent3& volume_extent) const;

  const RenderSettings& settings() const { return settings_; }
  const TransferFunction& transfer() const { return *transfer_; }
  RenderKernel kernel() const { return kernel_; }

 private:
  // fn(eye, x, y, ray) for each pixel (x, y) of `window` in the final frame of both eyes, with
  // the samples of its ray (the rig's method; n = 0 when it misses the volume).
  template <typename Fn>
  void ForEachRay(const StereoRig& rig, const PixelWindow& window, const Extent3& volume_extent,
                  Fn&& fn) const;

  RenderSettings settings_;
  std::shared_ptr<const TransferFunction> transfer_;
  RenderKernel kernel_;
  PaperTransfer ramp_{0};  // the gray ramp, for kPackets and kRampScalar
};

// The samples a chord of length `chord` gets: the m >= 0 with (m + 1/2) step < chord.
int64_t SampleCount(double chord, double step);

}  // namespace stereobs::render
