// Where a search task's lesion may be: uniformly in a box around the signal's nominal centre, a
// lateral square and a depth range in voxels, each signal-present image's centre drawn from its
// own stream; and the observers' candidate locations, a grid over the box.
//
//   SearchRegion r{4.0, {-6.0, 6.0}};
//   std::array<double, 3> c = SearchLocation(seed, 17, nominal, r);   // image 17's lesion
//   std::vector<std::array<double, 3>> grid = CandidateGrid(nominal, r, 1.0, 3.0);
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "stereobs/core/config.h"
#include "stereobs/core/grid.h"
#include "stereobs/object/signal.h"

namespace stereobs::object {

struct SearchRegion {
  double lateral = 0;                 // half-width in x and in y, voxels (0: the centre's column)
  std::array<double, 2> depth{0, 0};  // z offsets from the nominal centre, [near, far], voxels
};

// The lesion centre (voxel coordinates) of signal-present image `index`: the nominal centre
// plus (u0, u1) uniform in [-lateral, lateral]^2 and u2 uniform in [depth[0], depth[1]], the
// uniforms 0, 1 and 2 of the image's kSearchLocations stream.
std::array<double, 3> SearchLocation(uint64_t seed, uint32_t index,
                                     const std::array<double, 3>& nominal,
                                     const SearchRegion& region);

// Candidate locations: x and y at nominal + k lateral_step for every k with |k lateral_step| <=
// lateral, and z at nominal + depth[0] + m depth_step up to depth[1] (the far end included when
// the step reaches it), z slowest, then y, then x. A zero extent gives one candidate along it.
std::vector<std::array<double, 3>> CandidateGrid(const std::array<double, 3>& nominal,
                                                 const SearchRegion& region, double lateral_step,
                                                 double depth_step);

// The configured signal (signal.type, size, amplitude, sampling) of signal-present image
// `index` of a search: at SearchLocation of the nominal (signal.offset_x, signal.offset_y,
// signal.depth), in those keys' units (voxels from the volume's axis and from its front face).
std::shared_ptr<const Signal> SearchSignal(const Config& config, const Extent3& extent,
                                           const SearchRegion& region, uint64_t seed,
                                           uint32_t index);
// An Error naming the region unless each of its eight corners puts the signal's centre inside
// the volume (the checks CreateSignal makes of the nominal centre).
void CheckSearchRegion(const Config& config, const Extent3& extent, const SearchRegion& region);

}  // namespace stereobs::object
