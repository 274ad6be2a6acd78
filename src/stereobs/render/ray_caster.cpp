#include "stereobs/render/ray_caster.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <type_traits>

#include "stereobs/core/check.h"
#include "stereobs/core/error.h"
#include "stereobs/core/parallel.h"
#include "stereobs/render/packet_caster.h"
#include "stereobs/render/ray_box.h"
#include "stereobs/render/transfer_functions.h"
#include "stereobs/render/volume_sampler.h"
#include "stereobs/render/voxel_ray.h"

namespace stereobs::render {

CompositeMode ParseCompositeMode(const std::string& name) {
  if (name == "composite") return CompositeMode::kFrontToBack;
  if (name == "mip") return CompositeMode::kMaximum;
  if (name == "xray") return CompositeMode::kXray;
  throw Error("unknown render mode '" + name + "' (valid: composite, mip, xray)");
}

std::string CompositeModeName(CompositeMode mode) {
  switch (mode) {
    case CompositeMode::kFrontToBack:
      return "composite";
    case CompositeMode::kMaximum:
      return "mip";
    case CompositeMode::kXray:
      return "xray";
  }
  return "?";
}

RenderCounters& RenderCounters::operator+=(const RenderCounters& o) {
  rays += o.rays;
  rays_hit += o.rays_hit;
  samples += o.samples;
  samples_saved += o.samples_saved;
  return *this;
}

int64_t SampleCount(double chord, double step) {
  const double q = chord / step - 0.5;
  // Saturated: a count past int64 (a step of 1e-300) must not wrap to nonsense.
  if (!(q < 9.0e18)) return q > 0 ? std::numeric_limits<int64_t>::max() : 0;
  return q > 0 ? static_cast<int64_t>(std::ceil(q)) : 0;
}

namespace {

// Front to back in terms of the remaining transmittance T = 1 - A:
//   C += T alpha c;  T *= 1 - alpha,
// the same as A += (1 - A) alpha, with one multiplication on the loop-carried chain.
struct Compositing {
  float color = 0, transmittance = 1;
  int64_t m = 0;  // next sample
  bool done = false;
};

template <Sampling S, typename Reader>
float SampleAt(const Reader& r, const VoxelRay& ray, int64_t m) {
  const float fm = static_cast<float>(m);
  const float u = ray.u + fm * ray.du, v = ray.v + fm * ray.dv, w = ray.w + fm * ray.dw;
  return S == Sampling::kTrilinear ? r.Trilinear(u, v, w) : r.Nearest(u, v, w);
}

template <Sampling S, typename Reader, typename TF>
void CompositeStep(const Reader& r, const VoxelRay& ray, const TF& tf, float termination,
                   Compositing& c) {
  const ColorOpacity co = tf(SampleAt<S>(r, ray, c.m));
  c.color += c.transmittance * co.opacity * co.color;
  c.transmittance *= 1.0f - co.opacity;
  ++c.m;
  c.done = c.m == ray.n || c.transmittance < termination;
}

void Count(const VoxelRay& ray, int64_t taken, RenderCounters& counters) {
  counters.samples += taken;
  counters.samples_saved += ray.n - taken;
}

template <Sampling S, CompositeMode M, typename Reader, typename TF>
float March(const Reader& r, const VoxelRay& ray, const TF& tf, float termination,
            RenderCounters& counters) {
  if constexpr (M == CompositeMode::kFrontToBack) {
    Compositing c;
    c.done = ray.n == 0;
    while (!c.done) CompositeStep<S>(r, ray, tf, termination, c);
    Count(ray, c.m, counters);
    return c.color;
  } else {
    float maximum = 0, sum = 0;
    for (int64_t m = 0; m < ray.n; ++m) {
      const float value = SampleAt<S>(r, ray, m);
      if constexpr (M == CompositeMode::kXray)
        sum += value;
      else
        maximum = std::max(maximum, tf(value).color);
    }
    Count(ray, ray.n, counters);
    return M == CompositeMode::kXray ? sum : maximum;  // the sum is times step by the caller
  }
}

template <typename Reader, typename TF>
float MarchDispatch(const Reader& r, const VoxelRay& ray, const TF& tf, const RenderSettings& s,
                    RenderCounters& counters) {
  const float termination = static_cast<float>(s.termination);
  const bool tri = s.sampling == Sampling::kTrilinear;
  switch (s.mode) {
    case CompositeMode::kFrontToBack:
      return tri ? March<Sampling::kTrilinear, CompositeMode::kFrontToBack>(r, ray, tf, termination,
                                                                            counters)
                 : March<Sampling::kNearest, CompositeMode::kFrontToBack>(r, ray, tf, termination,
                                                                          counters);
    case CompositeMode::kMaximum:
      return tri ? March<Sampling::kTrilinear, CompositeMode::kMaximum>(r, ray, tf, termination,
                                                                        counters)
                 : March<Sampling::kNearest, CompositeMode::kMaximum>(r, ray, tf, termination,
                                                                      counters);
    case CompositeMode::kXray:
      return static_cast<float>(s.step) * (tri ? March<Sampling::kTrilinear, CompositeMode::kXray>(
                                                     r, ray, tf, termination, counters)
                                               : March<Sampling::kNearest, CompositeMode::kXray>(
                                                     r, ray, tf, termination, counters));
  }
  return 0;
}

// One row of rays, one at a time; rays that miss the volume leave their pixels black.
template <typename Reader, typename TF>
void MarchRow(const Reader& r, const VoxelRay* rays, size_t count, const TF& tf,
              const RenderSettings& s, float* out, RenderCounters& counters) {
  for (size_t i = 0; i < count; ++i)
    if (rays[i].n != 0) out[i] = MarchDispatch(r, rays[i], tf, s, counters);
}

// One row of rays in SIMD packets.
void PacketRow(const PacketVolume& volume, const VoxelRay* rays, size_t count, float alpha0,
               float termination, float* out, RenderCounters& counters) {
  int64_t taken[kMaxPacketRow];
  CompositePackets(volume, rays, count, alpha0, termination, out, taken);
  for (size_t i = 0; i < count; ++i) {
    counters.samples += taken[i];
    counters.samples_saved += rays[i].n - taken[i];
  }
}

}  // namespace

RayCaster::RayCaster(RenderSettings settings, std::shared_ptr<const TransferFunction> transfer)
    : settings_(settings), transfer_(std::move(transfer)) {
  STEREOBS_CHECK(settings_.step > 0 && transfer_ != nullptr);
  STEREOBS_CHECK(settings_.termination >= 0 && settings_.termination < 1);
  const std::optional<float> ramp = transfer_->GrayRampOpacity();
  if (ramp) ramp_ = PaperTransfer(*ramp);
  const bool packets = settings_.simd && ramp && settings_.mode == CompositeMode::kFrontToBack &&
                       settings_.sampling == Sampling::kTrilinear;
  kernel_ = packets ? RenderKernel::kPackets
            : ramp  ? RenderKernel::kRampScalar
                    : RenderKernel::kGeneric;
}

Image<float> RayCaster::Render(const object::Volume& volume, const Camera& camera,
                               RenderCounters* counters) const {
  return Render(volume, camera, {0, 0, camera.width(), camera.height()}, counters);
}

Image<float> RayCaster::Render(const object::Volume& volume, const Camera& camera,
                               const PixelWindow& window, RenderCounters* counters) const {
  return Render(Pad(volume, settings_.simd), camera, window, counters);
}

Image<float> RayCaster::Render(const PaddedVolume& volume, const Camera& camera,
                               const PixelWindow& window, RenderCounters* counters) const {
  STEREOBS_CHECK(window.x0 >= 0 && window.y0 >= 0 && window.width >= 0 && window.height >= 0);
  STEREOBS_CHECK(window.x0 + window.width <= camera.width());
  STEREOBS_CHECK(window.y0 + window.height <= camera.height());
  Image<float> image(window.width, window.height);
  image.PlaceIn(window.x0, window.y0, camera.width(), camera.height());
  // Square tiles keep neighbouring rays, which read the same voxels, close in time.
  constexpr int64_t kTile = kMaxPacketRow;
  const int64_t tiles_x = (window.width + kTile - 1) / kTile;
  const int64_t tiles = tiles_x * ((window.height + kTile - 1) / kTile);
  std::vector<RenderCounters> tile_counters(static_cast<size_t>(tiles));
  const Extent3 extent = std::visit([](const auto& g) { return g.volume_extent; }, volume);
  const RaySetup setup = RaySetupFor(camera, extent, settings_.step);
  const auto termination = static_cast<float>(settings_.termination);
  std::visit(
      [&](const auto& grid) {
        const VolumeSampler reader(grid);
        using Voxel = typename std::decay_t<decltype(grid)>::value_type;
        // The packets need 8-bit voxels and word offsets within 32 bits; they read the corner
        // words, built here when the volume came without them. Other volumes go one ray at a
        // time, bit-identical.
        std::vector<uint32_t, LargeAllocator<uint32_t>> built;
        std::optional<PacketVolume> packets;
        if constexpr (std::is_same_v<Voxel, uint8_t>) {
          if (kernel_ == RenderKernel::kPackets && grid.data.size() < kMaxPacketVoxels) {
            if (grid.corners.empty()) built = CornerWords(grid);
            const uint32_t* words = (grid.corners.empty() ? built.data() : grid.corners.data()) +
                                    (reader.origin - grid.data.data());
            packets =
                PacketVolume{words, static_cast<int32_t>(reader.sy),
                             static_cast<int32_t>(reader.sz), static_cast<int32_t>(reader.shift)};
          }
        }
        // One task per tile: each pixel is computed once, whatever the thread count.
        ParallelFor(0, tiles, [&](int64_t tile) {
          RenderCounters& c = tile_counters[static_cast<size_t>(tile)];
          const int64_t tx = (tile % tiles_x) * kTile, ty = (tile / tiles_x) * kTile;
          const int64_t x_end = std::min(tx + kTile, window.width);
          for (int64_t y = ty; y < std::min(ty + kTile, window.height); ++y) {
            VoxelRay rays[kTile];
            const size_t count = static_cast<size_t>(x_end - tx);
            SetUpRays(setup, window.x0 + tx, window.y0 + y, count, rays);
            for (int64_t x = tx; x < x_end; ++x) {
              VoxelRay& r = rays[x - tx];
              if (r.n < 0)  // the few rays the lanes leave to the scalar functions
                r = ToVoxelRay(camera.PixelRay(static_cast<double>(window.x0 + x) + 0.5,
                                               static_cast<double>(window.y0 + y) + 0.5),
                               extent, settings_.step);
              ++c.rays;
              c.rays_hit += r.n > 0;
            }
            float* out = &image(tx, y);
            if (packets)
              PacketRow(*packets, rays, count, ramp_.alpha0(), termination, out, c);
            else if (kernel_ == RenderKernel::kGeneric)
              MarchRow(reader, rays, count, *transfer_, settings_, out, c);
            else
              MarchRow(reader, rays, count, ramp_, settings_, out, c);
          }
        });
      },
      volume);
  if (counters)
    for (const RenderCounters& c : tile_counters) *counters += c;
  return image;
}

template <typename Fn>
void RayCaster::ForEachRay(const StereoRig& rig, const PixelWindow& window, const Extent3& e,
                           Fn&& fn) const {
  const RigParams& p = rig.params();
  const int64_t d = p.method == StereoMethod::kParallelTrim ? std::llround(rig.Delta()) : 0;
  for (const Eye eye : {Eye::kLeft, Eye::kRight}) {
    const Camera camera =
        p.method == StereoMethod::kOffAxis ? rig.OffAxisEye(eye) : rig.ParallelEye(eye);
    // Column x of the final left image is column x + delta of its widened frustum.
    const int64_t shift = eye == Eye::kLeft ? d : 0;
    for (int64_t y = window.y0; y < window.y0 + window.height; ++y)
      for (int64_t x = window.x0; x < window.x0 + window.width; ++x)
        fn(eye, x, y,
           ToVoxelRay(
               camera.PixelRay(static_cast<double>(x + shift) + 0.5, static_cast<double>(y) + 0.5),
               e, settings_.step));
  }
}

object::VoxelBox RayCaster::Footprint(const StereoRig& rig, const PixelWindow& window,
                                      const Extent3& e) const {
  std::array<float, 3> lo{1e30f, 1e30f, 1e30f}, hi{-1e30f, -1e30f, -1e30f};
  ForEachRay(rig, window, e, [&](Eye, int64_t, int64_t, const VoxelRay& r) {
    if (r.n == 0) return;
    // Samples lie on the segment from the first to the last.
    const float last = static_cast<float>(r.n - 1);
    const std::array<float, 3> a{r.u, r.v, r.w},
        b{r.u + last * r.du, r.v + last * r.dv, r.w + last * r.dw};
    for (int i = 0; i < 3; ++i) {
      lo[i] = std::min({lo[i], a[i], b[i]});
      hi[i] = std::max({hi[i], a[i], b[i]});
    }
  });
  object::VoxelBox box;
  const std::array<int64_t, 3> n{e.nx, e.ny, e.nz};
  for (int i = 0; i < 3; ++i) {
    if (lo[i] > hi[i]) return {};  // no ray meets the volume
    // Reads are at floor(u) and floor(u) + 1; one voxel more each way for rounding.
    box.lo[i] = std::clamp<int64_t>(static_cast<int64_t>(std::floor(lo[i])) - 1, 0, n[i]);
    box.hi[i] = std::clamp<int64_t>(static_cast<int64_t>(std::floor(hi[i])) + 3, 0, n[i]);
  }
  return box;
}

std::array<PixelWindow, 2> RayCaster::WindowsReading(const StereoRig& rig,
                                                     const PixelWindow& window,
                                                     const object::VoxelBox& box,
                                                     const Extent3& e) const {
  std::array<std::array<int64_t, 4>, 2> bounds;  // x0, y0, x1, y1 (inclusive) per eye
  constexpr int64_t kBig = std::numeric_limits<int64_t>::max();
  bounds.fill({kBig, kBig, -kBig, -kBig});
  if (!box.empty())
    ForEachRay(rig, window, e, [&](Eye eye, int64_t x, int64_t y, const VoxelRay& r) {
      if (r.n == 0) return;
      // A sample at u reads voxels floor(u) and floor(u) + 1 (round(u) when nearest): voxels
      // [lo, hi) are read from u in [lo - 1, hi). A voxel more each way for the rounding
      // of the samples' positions, in the lanes as here.
      const std::array<double, 3> a{r.u, r.v, r.w};
      const std::array<double, 3> step{r.du, r.dv, r.dw};
      const double last = static_cast<double>(r.n - 1);
      double t0 = 0, t1 = last;  // the segment of samples, in steps
      for (int i = 0; i < 3 && t0 <= t1; ++i) {
        const double lo = static_cast<double>(box.lo[i]) - 2,
                     hi = static_cast<double>(box.hi[i]) + 1;
        if (step[i] == 0) {
          if (a[i] < lo || a[i] > hi) t0 = 1, t1 = 0;
          continue;
        }
        double ta = (lo - a[i]) / step[i], tb = (hi - a[i]) / step[i];
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
      }
      if (t0 > t1) return;
      std::array<int64_t, 4>& b = bounds[eye == Eye::kLeft ? 0 : 1];
      b = {std::min(b[0], x), std::min(b[1], y), std::max(b[2], x), std::max(b[3], y)};
    });
  std::array<PixelWindow, 2> out;
  for (size_t k = 0; k < 2; ++k) {
    const std::array<int64_t, 4>& b = bounds[k];
    if (b[0] > b[2]) continue;
    out[k] = {b[0], b[1], b[2] - b[0] + 1, b[3] - b[1] + 1};
  }
  return out;
}

StereoPair RayCaster::RenderStereo(const object::Volume& volume, const StereoRig& rig,
                                   RenderCounters* counters) const {
  const RigParams& p = rig.params();
  return RenderStereo(Pad(volume, settings_.simd), rig, {0, 0, p.width, p.height}, counters);
}

StereoPair RayCaster::RenderStereo(const PaddedVolume& padded, const StereoRig& rig,
                                   const PixelWindow& window, RenderCounters* counters) const {
  return RenderStereoWindows(padded, rig, {window, window}, counters);
}

StereoPair RayCaster::RenderStereoWindows(const PaddedVolume& padded, const StereoRig& rig,
                                          const std::array<PixelWindow, 2>& windows,
                                          RenderCounters* counters) const {
  const RigParams& p = rig.params();
  if (p.method == StereoMethod::kOffAxis) {
    return {Render(padded, rig.OffAxisEye(Eye::kLeft), windows[0], counters),
            Render(padded, rig.OffAxisEye(Eye::kRight), windows[1], counters)};
  }
  const double delta = rig.Delta();
  const int64_t d = std::llround(delta);
  STEREOBS_CHECK(std::fabs(delta - static_cast<double>(d)) < 1e-6);
  // The widened parallel frusta: the left image drops its first delta columns, the right its
  // last delta, so column x of the final left image is column x + delta of its frustum.
  PixelWindow left = windows[0];
  left.x0 += d;
  StereoPair pair{Render(padded, rig.ParallelEye(Eye::kLeft), left, counters),
                  Render(padded, rig.ParallelEye(Eye::kRight), windows[1], counters)};
  // Both in the final (trimmed) frame.
  pair.left.PlaceIn(windows[0].x0, windows[0].y0, p.width, p.height);
  pair.right.PlaceIn(windows[1].x0, windows[1].y0, p.width, p.height);
  return pair;
}

}  // namespace stereobs::render
