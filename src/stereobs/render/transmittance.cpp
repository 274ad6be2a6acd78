#include "stereobs/render/transmittance.h"

#include <algorithm>
#include <cmath>

#include "stereobs/render/ray_box.h"
#include "stereobs/render/volume_sampler.h"

namespace stereobs::render {
namespace {

template <typename T>
double MeanTransparency(const Grid3<T>& g, const TransferFunction& transfer) {
  double sum = 0;
  if constexpr (std::is_same_v<T, uint8_t>) {
    std::vector<int64_t> histogram(256);
    for (int64_t n = 0; n < g.size(); ++n) ++histogram[g[n]];
    for (int v = 0; v < 256; ++v)
      sum += static_cast<double>(histogram[static_cast<size_t>(v)]) *
             (1.0 - transfer(static_cast<float>(v)).opacity);
  } else {
    for (int64_t n = 0; n < g.size(); ++n) sum += 1.0 - transfer(g[n]).opacity;
  }
  return sum / static_cast<double>(g.size());
}

}  // namespace

TransmittanceProfile MeasureTransmittance(const object::Volume& volume, const Camera& camera,
                                          const RenderSettings& settings,
                                          const TransferFunction& transfer, int64_t region) {
  TransmittanceProfile profile;
  const Extent3 e = object::ExtentOf(volume);
  const auto nx = static_cast<double>(e.nx), ny = static_cast<double>(e.ny),
             nz = static_cast<double>(e.nz);
  const int64_t depths =
      static_cast<int64_t>(std::ceil(std::sqrt(nx * nx + ny * ny + nz * nz))) + 1;
  std::vector<double> sum(static_cast<size_t>(depths), 0.0);
  std::vector<int64_t> count(static_cast<size_t>(depths), 0);
  const Box box = VolumeBox(nx, ny, nz);
  const int64_t x0 = std::max<int64_t>(0, camera.width() / 2 - region / 2);
  const int64_t y0 = std::max<int64_t>(0, camera.height() / 2 - region / 2);
  const int64_t x1 = std::min(camera.width(), x0 + region),
                y1 = std::min(camera.height(), y0 + region);
  // The ray caster's sample positions and interpolation, without early termination.
  const PaddedVolume padded = Pad(volume, false);
  std::visit(
      [&](const auto& grid) {
        const VolumeSampler sampler(
            std::get<PaddedGrid<typename std::decay_t<decltype(grid)>::value_type>>(padded));
        profile.per_sample = MeanTransparency(grid, transfer);
        for (int64_t y = y0; y < y1; ++y) {
          for (int64_t x = x0; x < x1; ++x) {
            const Ray ray =
                camera.PixelRay(static_cast<double>(x) + 0.5, static_cast<double>(y) + 0.5);
            const Interval hit = IntersectBox(ray, box);
            if (!hit.hit) continue;
            ++profile.rays;
            const double chord = hit.exit - hit.enter;
            double transmittance = 1.0;
            int64_t m = 0;
            const int64_t n = SampleCount(chord, settings.step);
            for (int64_t d = 0; d < depths && static_cast<double>(d) <= chord; ++d) {
              // Samples with (m + 1/2) step <= d have been composited by depth d.
              for (; m < n &&
                     (static_cast<double>(m) + 0.5) * settings.step <= static_cast<double>(d);
                   ++m) {
                const double t = hit.enter + (static_cast<double>(m) + 0.5) * settings.step;
                const std::array<double, 3> p = WorldToVoxel(ray.origin + ray.direction * t, e);
                const float u = static_cast<float>(p[0]), v = static_cast<float>(p[1]),
                            w = static_cast<float>(p[2]);
                const float value = settings.sampling == Sampling::kTrilinear
                                        ? sampler.Trilinear(u, v, w)
                                        : sampler.Nearest(u, v, w);
                transmittance *= 1.0 - transfer(value).opacity;
              }
              sum[static_cast<size_t>(d)] += transmittance;
              ++count[static_cast<size_t>(d)];
            }
          }
        }
      },
      volume);
  for (int64_t d = 0; d < depths; ++d) {
    if (count[static_cast<size_t>(d)] == 0) break;
    profile.depth.push_back(static_cast<double>(d));
    const double t =
        sum[static_cast<size_t>(d)] / static_cast<double>(count[static_cast<size_t>(d)]);
    profile.measured.push_back(t);
    const double samples = static_cast<double>(
        SampleCount(static_cast<double>(d) + 0.5 * settings.step, settings.step));
    profile.independent.push_back(std::pow(profile.per_sample, samples));
    if (profile.depth_1_over_e < 0 && t < std::exp(-1.0))
      profile.depth_1_over_e = static_cast<double>(d);
    if (profile.depth_1_percent < 0 && t < 0.01) profile.depth_1_percent = static_cast<double>(d);
  }
  return profile;
}

}  // namespace stereobs::render
