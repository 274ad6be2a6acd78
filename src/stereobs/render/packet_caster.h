// The fast path of the ray caster for its default case: 8-bit voxels, trilinear sampling,
// front-to-back compositing with the paper's transfer function. Rays go in packets, one per
// SIMD lane (Highway, with the widest instruction set the processor has chosen at run time),
// each lane stopping on its own at early termination.
//
// It performs, lane by lane, exactly the float operations of the scalar March in ray_caster.cpp
// (no fused multiply-add, same order), so its pixels equal the scalar ones bit for bit; the
// tests check that.
#pragma once

#include <cstddef>
#include <cstdint>

#include "stereobs/render/voxel_ray.h"

namespace stereobs::render {

struct PacketVolume {
  const uint8_t* origin;  // voxel (0, 0, 0) of a padded volume (volume_sampler.h)
  int32_t sy, sz;         // strides of the padded volume, in voxels
  int32_t shift = 0;      // added to every voxel offset (VolumeSampler::shift)
};

// Composites `count` rays; writes out[r] and taken[r] (samples taken) for each.
void CompositePackets(const PacketVolume& volume, const VoxelRay* rays, size_t count, float alpha0,
                      float termination, float* out, int64_t* taken);

// The name of the instruction set the packets run on ("AVX3", "AVX2", "SSE4", ...).
const char* PacketTarget();

}  // namespace stereobs::render
