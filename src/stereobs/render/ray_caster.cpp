#include "stereobs/render/ray_caster.h"

#include <algorithm>
#include <cmath>

#include "stereobs/core/check.h"
#include "stereobs/core/error.h"
#include "stereobs/core/parallel.h"
#include "stereobs/render/ray_box.h"
#include "stereobs/render/transfer_functions.h"
#include "stereobs/render/volume_sampler.h"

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
  return q > 0 ? static_cast<int64_t>(std::ceil(q)) : 0;
}

namespace {

// A ray in voxel coordinates: sample m at start + m * delta, n samples.
struct VoxelRay {
  float u, v, w;     // first sample
  float du, dv, dw;  // one step
  int64_t n;
};

template <Sampling S, CompositeMode M, typename Reader, typename TF>
float March(const Reader& r, const VoxelRay& ray, const TF& tf, float termination,
            RenderCounters& counters) {
  float color = 0, alpha = 0, maximum = 0, sum = 0;
  int64_t m = 0;
  for (; m < ray.n; ++m) {
    const float fm = static_cast<float>(m);
    const float u = ray.u + fm * ray.du, v = ray.v + fm * ray.dv, w = ray.w + fm * ray.dw;
    const float value = S == Sampling::kTrilinear ? r.Trilinear(u, v, w) : r.Nearest(u, v, w);
    if constexpr (M == CompositeMode::kXray) {
      sum += value;
    } else if constexpr (M == CompositeMode::kMaximum) {
      maximum = std::max(maximum, tf(value).color);
    } else {
      const ColorOpacity co = tf(value);
      const float weight = (1.0f - alpha) * co.opacity;
      color += weight * co.color;
      alpha += weight;
      if (1.0f - alpha < termination) {
        ++m;
        break;
      }
    }
  }
  counters.samples += m;
  counters.samples_saved += ray.n - m;
  if constexpr (M == CompositeMode::kXray) return sum;  // times step by the caller
  if constexpr (M == CompositeMode::kMaximum) return maximum;
  return color;
}

template <typename Reader, typename TF>
float MarchDispatch(const Reader& r, const VoxelRay& ray, const TF& tf,
                    const RenderSettings& s, RenderCounters& counters) {
  const float termination = static_cast<float>(s.termination);
  const bool tri = s.sampling == Sampling::kTrilinear;
  switch (s.mode) {
    case CompositeMode::kFrontToBack:
      return tri ? March<Sampling::kTrilinear, CompositeMode::kFrontToBack>(r, ray, tf, termination, counters)
                 : March<Sampling::kNearest, CompositeMode::kFrontToBack>(r, ray, tf, termination, counters);
    case CompositeMode::kMaximum:
      return tri ? March<Sampling::kTrilinear, CompositeMode::kMaximum>(r, ray, tf, termination, counters)
                 : March<Sampling::kNearest, CompositeMode::kMaximum>(r, ray, tf, termination, counters);
    case CompositeMode::kXray:
      return static_cast<float>(s.step) *
             (tri ? March<Sampling::kTrilinear, CompositeMode::kXray>(r, ray, tf, termination, counters)
                  : March<Sampling::kNearest, CompositeMode::kXray>(r, ray, tf, termination, counters));
  }
  return 0;
}

// The ray in voxel coordinates, clipped to the box; n = 0 when it misses.
VoxelRay ToVoxelRay(const Ray& ray, const Extent3& e, double step) {
  const auto nx = static_cast<double>(e.nx), ny = static_cast<double>(e.ny),
             nz = static_cast<double>(e.nz);
  const Interval hit = IntersectBox(ray, VolumeBox(nx, ny, nz));
  VoxelRay r{};
  if (!hit.hit) return r;
  r.n = SampleCount(hit.exit - hit.enter, step);
  const double t = hit.enter + 0.5 * step;
  // World (x, y, z) to voxel coordinates: x + n/2 - 1/2.
  r.u = static_cast<float>(ray.origin.x + ray.direction.x * t + nx / 2 - 0.5);
  r.v = static_cast<float>(ray.origin.y + ray.direction.y * t + ny / 2 - 0.5);
  r.w = static_cast<float>(ray.origin.z + ray.direction.z * t + nz / 2 - 0.5);
  r.du = static_cast<float>(ray.direction.x * step);
  r.dv = static_cast<float>(ray.direction.y * step);
  r.dw = static_cast<float>(ray.direction.z * step);
  return r;
}

}  // namespace

RayCaster::RayCaster(RenderSettings settings, std::shared_ptr<const TransferFunction> transfer)
    : settings_(settings), transfer_(std::move(transfer)) {
  STEREOBS_CHECK(settings_.step > 0 && transfer_ != nullptr);
  STEREOBS_CHECK(settings_.termination >= 0 && settings_.termination < 1);
}

float RayCaster::CastRay(const object::Volume& volume, const Ray& ray,
                         RenderCounters* counters) const {
  RenderCounters local;
  const VoxelRay vr = ToVoxelRay(ray, object::ExtentOf(volume), settings_.step);
  local.rays = 1;
  local.rays_hit = vr.n > 0;
  const float value = std::visit(
      [&](const auto& grid) {
        const VolumeSampler reader(grid);
        if (const auto* paper = dynamic_cast<const PaperTransfer*>(transfer_.get()))
          return MarchDispatch(reader, vr, *paper, settings_, local);
        return MarchDispatch(reader, vr, *transfer_, settings_, local);
      },
      volume);
  if (counters) *counters += local;
  return value;
}

Image<float> RayCaster::Render(const object::Volume& volume, const Camera& camera,
                               RenderCounters* counters) const {
  return Render(volume, camera, {0, 0, camera.width(), camera.height()}, counters);
}

Image<float> RayCaster::Render(const object::Volume& volume, const Camera& camera,
                               const PixelWindow& window, RenderCounters* counters) const {
  STEREOBS_CHECK(window.x0 >= 0 && window.y0 >= 0 && window.width >= 0 && window.height >= 0);
  STEREOBS_CHECK(window.x0 + window.width <= camera.width());
  STEREOBS_CHECK(window.y0 + window.height <= camera.height());
  Image<float> image(window.width, window.height);
  std::vector<RenderCounters> rows(static_cast<size_t>(window.height));
  const Extent3 extent = object::ExtentOf(volume);
  std::visit(
      [&](const auto& grid) {
        const VolumeSampler reader(grid);
        const auto* paper = dynamic_cast<const PaperTransfer*>(transfer_.get());
        // One task per row: each pixel is computed once, whatever the thread count.
        ParallelFor(0, window.height, [&](int64_t y) {
          RenderCounters& c = rows[static_cast<size_t>(y)];
          for (int64_t x = 0; x < window.width; ++x) {
            const Ray ray = camera.PixelRay(static_cast<double>(window.x0 + x) + 0.5,
                                            static_cast<double>(window.y0 + y) + 0.5);
            const VoxelRay vr = ToVoxelRay(ray, extent, settings_.step);
            ++c.rays;
            if (vr.n == 0) continue;
            ++c.rays_hit;
            image(x, y) = paper ? MarchDispatch(reader, vr, *paper, settings_, c)
                                : MarchDispatch(reader, vr, *transfer_, settings_, c);
          }
        });
      },
      volume);
  if (counters)
    for (const RenderCounters& c : rows) *counters += c;
  return image;
}

StereoPair RayCaster::RenderStereo(const object::Volume& volume, const StereoRig& rig,
                                   RenderCounters* counters) const {
  const RigParams& p = rig.params();
  if (p.method == StereoMethod::kOffAxis) {
    return {Render(volume, rig.OffAxisEye(Eye::kLeft), counters),
            Render(volume, rig.OffAxisEye(Eye::kRight), counters)};
  }
  const double delta = rig.Delta();
  const int64_t d = std::llround(delta);
  STEREOBS_CHECK(std::fabs(delta - static_cast<double>(d)) < 1e-6);
  // The widened parallel frusta; keep columns [delta, delta + w) of the left, [0, w) of the right.
  return {Render(volume, rig.ParallelEye(Eye::kLeft), {d, 0, p.width, p.height}, counters),
          Render(volume, rig.ParallelEye(Eye::kRight), {0, 0, p.width, p.height}, counters)};
}

}  // namespace stereobs::render
