// Reading a volume between voxel centres, as a GPU reads a 3D texture: trilinear or nearest,
// clamp-to-edge. Coordinates are voxel coordinates (voxel (i, j, k) at (i, j, k)).
//
// The sampler reads a copy of the volume padded by one voxel on every side with the edge voxels
// repeated, which is clamp-to-edge exactly, so the inner loop needs no clamping.
//
//   const PaddedVolume padded = Pad(volume);
//   std::visit([](const auto& p) { VolumeSampler s(p); s.Trilinear(10.25f, 3.5f, 0.0f); }, padded);
#pragma once

#include <array>
#include <cstdint>
#include <type_traits>
#include <variant>
#include <vector>

#include "stereobs/core/grid.h"
#include "stereobs/core/memory.h"
#include "stereobs/object/volume.h"

namespace stereobs::render {

template <typename T>
struct PaddedGrid {
  using value_type = T;
  Extent3 extent;                          // of the voxels held
  std::vector<T, LargeAllocator<T>> data;  // (nx + 2) (ny + 2) (nz + 2) voxels, x fastest
  // A region of a larger volume: the voxel index of the first voxel held, and the whole
  // volume's extent (whose box the rays are clipped to).
  std::array<int64_t, 3> offset{};
  Extent3 volume_extent;
  // 8-bit volumes: the paired layout the SIMD packets read (packet_caster.h), when built.
  std::vector<uint32_t, LargeAllocator<uint32_t>> corners;
};

using PaddedVolume = std::variant<PaddedGrid<uint8_t>, PaddedGrid<float>>;

// With `corners`, an 8-bit volume also gets the corner words of the SIMD packets, four times
// its bytes (a renderer given a volume without them builds them for each image it renders);
// volumes too large for the packets (kMaxPacketVoxels) get none. A region of a larger volume
// (Grid3::PlaceIn) keeps its place: rays are clipped to the whole volume's box and may only read
// voxels of the region (RayCaster::Footprint gives one that holds every voxel a set of rays
// reads).
PaddedVolume Pad(const object::Volume& volume, bool corners = true);

// The bytes Pad allocates for voxels of this extent and type, corner words
// included: for memory checks before a volume is made.
uint64_t PaddedBytes(const Extent3& extent, object::VoxelType type, bool corners = true);

// Gray level to float by table: a load instead of a conversion on the inner loop.
inline const auto kGrayToFloat = [] {
  std::array<float, 256> t{};
  for (int i = 0; i < 256; ++i) t[static_cast<size_t>(i)] = static_cast<float>(i);
  return t;
}();

template <typename T>
struct VolumeSampler {
  const T* origin;  // the first voxel held
  int64_t sy, sz;
  int64_t shift;  // added to i + sy j + sz k: minus the offset of a region

  explicit VolumeSampler(const PaddedGrid<T>& g)
      : sy(g.extent.nx + 2), sz((g.extent.nx + 2) * (g.extent.ny + 2)) {
    origin = g.data.data() + 1 + sy + sz;
    shift = -(g.offset[0] + sy * g.offset[1] + sz * g.offset[2]);
  }

  // Voxel (i, j, k) of the whole volume; valid within the region and its one-voxel padding.
  float At(int64_t i, int64_t j, int64_t k) const {
    return static_cast<float>(origin[shift + i + sy * j + sz * k]);
  }

  // Samples lie inside the volume's box (coordinates in [-1/2, n - 1/2]). Exact floor, as the
  // packets' (a rounding u + 1 would move u just below a whole number to the next cell).
  static int Floor(float u) {
    const int i = static_cast<int>(u);
    return i - (u < static_cast<float>(i));
  }

  float Nearest(float u, float v, float w) const {
    return At(Floor(u + 0.5f), Floor(v + 0.5f), Floor(w + 0.5f));
  }

  float Trilinear(float u, float v, float w) const {
    const int i = Floor(u), j = Floor(v), k = Floor(w);
    const float ax = u - static_cast<float>(i), ay = v - static_cast<float>(j),
                az = w - static_cast<float>(k);
    const T* p = origin + (shift + i + sy * j + sz * k);
    auto f = [](T x) {
      if constexpr (std::is_same_v<T, uint8_t>)
        return kGrayToFloat[x];
      else
        return static_cast<float>(x);
    };
    auto lerp = [](float a, float b, float t) { return a + t * (b - a); };
    const float c00 = lerp(f(p[0]), f(p[1]), ax);
    const float c10 = lerp(f(p[sy]), f(p[sy + 1]), ax);
    const float c01 = lerp(f(p[sz]), f(p[sz + 1]), ax);
    const float c11 = lerp(f(p[sz + sy]), f(p[sz + sy + 1]), ax);
    return lerp(lerp(c00, c10, ay), lerp(c01, c11, ay), az);
  }
};

}  // namespace stereobs::render
