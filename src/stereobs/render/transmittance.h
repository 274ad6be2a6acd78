// How deep the eye sees: the transmittance of the volume along the rays, against depth.
//
// With the paper's transfer function a voxel of gray level 128 has alpha = 0.025, so 1/e of the
// light is left after about 40 samples (10 voxels at step 0.25): a signal deeper than a few tens
// of voxels cannot reach the eye. This measures that on a real volume.
#pragma once

#include <cstdint>
#include <vector>

#include "stereobs/object/volume.h"
#include "stereobs/render/camera.h"
#include "stereobs/render/ray_caster.h"

namespace stereobs::render {

struct TransmittanceProfile {
  std::vector<double> depth;        // along the ray from where it enters the volume, voxels
  std::vector<double> measured;     // mean remaining transmittance over the rays, at each depth
  std::vector<double> independent;  // tau^(samples within depth): independent samples model
  double per_sample = 0;            // tau = mean of (1 - alpha(v)) over the volume's voxels
  double depth_1_over_e = -1;       // first depth where measured < 1/e; -1 if never
  double depth_1_percent = -1;      // first depth where measured < 0.01; -1 if never
  int64_t rays = 0;
};

// Marches the central `region` x `region` pixels of `camera` without early termination, for
// depths 0, 1, 2, ... up to the longest chord.
TransmittanceProfile MeasureTransmittance(const object::Volume& volume, const Camera& camera,
                                          const RenderSettings& settings,
                                          const TransferFunction& transfer, int64_t region = 16);

}  // namespace stereobs::render
