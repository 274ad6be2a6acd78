// The configuration keys of the visualization stage ([camera], [render], [transfer]) and the
// factory that reads them.
#pragma once

#include "stereobs/core/config.h"
#include "stereobs/core/grid.h"
#include "stereobs/render/camera.h"
#include "stereobs/render/ray_caster.h"

namespace stereobs::render {

void AddRenderKeys(Schema& schema);

struct RenderSetup {
  StereoRig rig;
  RayCaster caster;
};

// Checks what single keys cannot: the eyes outside and in front of the volume, a whole-pixel
// delta for parallel + trim, rays within RayCaster::kMaxSamplesPerRay, a valid table.
RenderSetup CreateRenderSetup(const Config& config, const Extent3& volume_extent);

// The memory one stereo pair of whole frames takes beside its volume: the padded copy the rays
// read, and both eyes' frames rendered, displayed and as PNGs (side by side, anaglyph).
uint64_t WholePairBytes(const RenderSetup& setup, const Extent3& volume_extent,
                        object::VoxelType type);

}  // namespace stereobs::render
