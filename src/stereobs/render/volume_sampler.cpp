#include "stereobs/render/volume_sampler.h"

#include <algorithm>

#include "stereobs/core/parallel.h"
#include "stereobs/render/packet_caster.h"

namespace stereobs::render {
namespace {

template <typename T>
PaddedGrid<T> PadGrid(const Grid3<T>& g) {
  const Extent3 e = g.extent();
  PaddedGrid<T> p;
  p.extent = e;
  p.offset = g.origin();
  p.volume_extent = g.whole_extent();
  p.data.resize(static_cast<size_t>((e.nx + 2) * (e.ny + 2) * (e.nz + 2)));
  const int64_t sy = e.nx + 2, sz = sy * (e.ny + 2);
  ParallelFor(0, e.nz + 2, [&](int64_t pk) {
    const int64_t k = std::clamp<int64_t>(pk - 1, 0, e.nz - 1);
    for (int64_t pj = 0; pj < e.ny + 2; ++pj) {
      const int64_t j = std::clamp<int64_t>(pj - 1, 0, e.ny - 1);
      T* row = p.data.data() + pk * sz + pj * sy;
      const T* src = &g(0, j, k);
      row[0] = src[0];
      std::copy(src, src + e.nx, row + 1);
      row[e.nx + 1] = src[e.nx - 1];
    }
  });
  return p;
}

}  // namespace

PaddedVolume Pad(const object::Volume& volume, bool corners) {
  PaddedVolume padded =
      std::visit([](const auto& g) -> PaddedVolume { return PadGrid(g); }, volume);
  auto* bytes = std::get_if<PaddedGrid<uint8_t>>(&padded);
  if (bytes && corners && bytes->data.size() < kMaxPacketVoxels)
    bytes->corners = CornerWords(*bytes);
  return padded;
}

uint64_t PaddedBytes(const Extent3& e, object::VoxelType type, bool corners) {
  const uint64_t padded = static_cast<uint64_t>(e.nx + 2) * static_cast<uint64_t>(e.ny + 2) *
                          static_cast<uint64_t>(e.nz + 2);
  const bool bytes = type == object::VoxelType::kUint8;
  return padded * (bytes ? 1 : sizeof(float)) + (bytes && corners ? padded * sizeof(uint32_t) : 0);
}

}  // namespace stereobs::render
