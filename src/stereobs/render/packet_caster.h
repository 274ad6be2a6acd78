// The fast path of the ray caster for its default case: 8-bit voxels, trilinear sampling,
// front-to-back compositing with the paper's transfer function. Rays go in packets, one per
// SIMD lane (Highway, with the widest instruction set the processor has chosen at run time),
// each lane stopping on its own at early termination.
//
// The packets read the volume in a paired layout, the corner words: word p of a padded volume
// holds the four voxels p, p + sz, p + sy, p + sy + sz (its y-z square), so the eight bytes at
// word p, one read per lane, are the eight corners of the cell whose first corner is p. The
// words take four times the volume's bytes and are built once per volume (CornerWords).
//
// It performs, lane by lane, exactly the float operations of the scalar March in ray_caster.cpp
// (no fused multiply-add, same order), so its pixels equal the scalar ones bit for bit; the
// tests check that.
#pragma once

#include <cstddef>
#include <cstdint>

#include <vector>

#include "stereobs/render/camera.h"
#include "stereobs/render/volume_sampler.h"
#include "stereobs/render/voxel_ray.h"

namespace stereobs::render {

struct PacketVolume {
  const uint32_t* words;  // the corner word of voxel (0, 0, 0) of a padded volume
  int32_t sy, sz;         // strides of the padded volume, in voxels
  int32_t shift = 0;      // added to every voxel offset (VolumeSampler::shift)
};

// The packets address words with 32-bit byte offsets: padded volumes of more voxels than this
// go through the scalar loop, and get no corner words.
constexpr size_t kMaxPacketVoxels = size_t{1} << 29;
// The most rays CompositePackets takes at once (a tile row of the ray caster).
constexpr int64_t kMaxPacketRow = 16;

// The corner words of a padded volume, one per voxel held and one more.
std::vector<uint32_t, LargeAllocator<uint32_t>> CornerWords(const PaddedGrid<uint8_t>& grid);

// Composites `count` <= kMaxPacketRow rays; writes out[r] and taken[r] (samples taken) for each.
void CompositePackets(const PacketVolume& volume, const VoxelRay* rays, size_t count, float alpha0,
                      float termination, float* out, int64_t* taken);

// What sets up a row of pixel rays in voxel space (Camera::PixelRay, then ToVoxelRay).
struct RaySetup {
  double eye[3];                       // the camera's eye
  double width, height;                // pixels
  double x_scale, y_scale, ndc_shift;  // projection m[0][0], m[1][1], m[2][0]
  double n[3];                         // the volume's extent, voxels
  double step;
};

RaySetup RaySetupFor(const Camera& camera, const Extent3& volume_extent, double step);

// Rays of pixels (x0 + l + 1/2, y + 1/2) for l < count, exactly as ToVoxelRay(PixelRay(...))
// gives them, several at a time (a lane whose ray runs parallel to a face, or any value that
// is not finite, takes the scalar functions).
void SetUpRays(const RaySetup& setup, int64_t x0, int64_t y, size_t count, VoxelRay* out);

// The name of the instruction set the packets run on ("AVX3", "AVX2", "SSE4", ...).
const char* PacketTarget();

}  // namespace stereobs::render
