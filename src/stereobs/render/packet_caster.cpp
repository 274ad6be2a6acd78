// Compiled once per SIMD target by Highway's foreach_target.h.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "stereobs/render/packet_caster.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep

#include <hwy/highway.h>

#include <algorithm>

#include "stereobs/render/packet_caster.h"

HWY_BEFORE_NAMESPACE();
namespace stereobs::render {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

void CompositePackets(const PacketVolume& volume, const VoxelRay* rays, size_t count, float alpha0,
                      float termination, float* out, int64_t* taken) {
  const hn::ScalableTag<float> df;
  const hn::RebindToSigned<decltype(df)> di;
  constexpr size_t kMaxLanes = HWY_MAX_BYTES / sizeof(float);
  const size_t lanes = hn::Lanes(df);
  const int32_t* base = reinterpret_cast<const int32_t*>(volume.origin);
  const auto one = hn::Set(df, 1.0f);
  const auto one_i = hn::Set(di, 1);
  const auto byte = hn::Set(di, 0xFF);
  const auto inv255 = hn::Set(df, 1.0f / 255.0f);
  const auto a0 = hn::Set(df, alpha0);
  const auto threshold = hn::Set(df, termination);
  const auto sy = hn::Set(di, volume.sy), sz = hn::Set(di, volume.sz);
  const auto syz = hn::Set(di, volume.sy + volume.sz);
  const auto shift = hn::Set(di, volume.shift);

  for (size_t first = 0; first < count; first += lanes) {
    const size_t k = std::min(lanes, count - first);
    alignas(64) float u0[kMaxLanes] = {}, v0[kMaxLanes] = {}, w0[kMaxLanes] = {};
    alignas(64) float du[kMaxLanes] = {}, dv[kMaxLanes] = {}, dw[kMaxLanes] = {};
    alignas(64) int32_t samples_in[kMaxLanes];
    // Lanes without samples (rays that miss, or no ray) still read memory: give them the first
    // sample of a ray that has some, so that every read stays inside the (region's) volume.
    const VoxelRay* valid = nullptr;
    for (size_t l = 0; l < k && !valid; ++l)
      if (rays[first + l].n > 0) valid = &rays[first + l];
    if (!valid) {
      for (size_t l = 0; l < k; ++l) out[first + l] = 0, taken[first + l] = 0;
      continue;
    }
    for (size_t l = 0; l < lanes; ++l) {
      const VoxelRay& r = l < k && rays[first + l].n > 0 ? rays[first + l] : *valid;
      u0[l] = r.u, v0[l] = r.v, w0[l] = r.w, du[l] = r.du, dv[l] = r.dv, dw[l] = r.dw;
      samples_in[l] = l < k ? static_cast<int32_t>(rays[first + l].n) : 0;
    }
    const auto U0 = hn::Load(df, u0), V0 = hn::Load(df, v0), W0 = hn::Load(df, w0);
    const auto DU = hn::Load(df, du), DV = hn::Load(df, dv), DW = hn::Load(df, dw);
    const auto n = hn::Load(di, samples_in);
    const auto clamp_m = hn::Max(hn::Sub(n, one_i), hn::Zero(di));
    auto color = hn::Zero(df), transmittance = one;
    auto samples = hn::Zero(di);
    for (int32_t m = 0;; ++m) {
      const auto M = hn::Set(di, m);
      // Lane active while it has samples left and light left: as the scalar loop's `done`.
      const auto active =
          hn::And(hn::RebindMask(df, hn::Lt(M, n)), hn::Ge(transmittance, threshold));
      if (hn::AllFalse(df, active)) break;
      // Finished lanes read their last sample again, so every read stays inside the volume.
      const auto fm = hn::ConvertTo(df, hn::Min(M, clamp_m));
      const auto u = hn::Add(U0, hn::Mul(fm, DU));
      const auto v = hn::Add(V0, hn::Mul(fm, DV));
      const auto w = hn::Add(W0, hn::Mul(fm, DW));
      // floor(x) = int(x + 1) - 1 for x > -1, as VolumeSampler::Floor.
      const auto i = hn::Sub(hn::ConvertTo(di, hn::Add(u, one)), one_i);
      const auto j = hn::Sub(hn::ConvertTo(di, hn::Add(v, one)), one_i);
      const auto kk = hn::Sub(hn::ConvertTo(di, hn::Add(w, one)), one_i);
      const auto ax = hn::Sub(u, hn::ConvertTo(df, i));
      const auto ay = hn::Sub(v, hn::ConvertTo(df, j));
      const auto az = hn::Sub(w, hn::ConvertTo(df, kk));
      const auto offset = hn::Add(shift, hn::Add(i, hn::Add(hn::Mul(sy, j), hn::Mul(sz, kk))));
      // Four 4-byte reads per lane give the eight corners: bytes 0 and 1 of each are the
      // voxels at x and x + 1.
      const auto g00 = hn::GatherOffset(di, base, offset);
      const auto g10 = hn::GatherOffset(di, base, hn::Add(offset, sy));
      const auto g01 = hn::GatherOffset(di, base, hn::Add(offset, sz));
      const auto g11 = hn::GatherOffset(di, base, hn::Add(offset, syz));
      auto lo = [&](decltype(g00) g) { return hn::ConvertTo(df, hn::And(g, byte)); };
      auto hi = [&](decltype(g00) g) {
        return hn::ConvertTo(df, hn::And(hn::ShiftRight<8>(g), byte));
      };
      auto lerp = [](decltype(u) a, decltype(u) b, decltype(u) t) {
        return hn::Add(a, hn::Mul(t, hn::Sub(b, a)));
      };
      const auto c00 = lerp(lo(g00), hi(g00), ax);
      const auto c10 = lerp(lo(g10), hi(g10), ax);
      const auto c01 = lerp(lo(g01), hi(g01), ax);
      const auto c11 = lerp(lo(g11), hi(g11), ax);
      const auto value = lerp(lerp(c00, c10, ay), lerp(c01, c11, ay), az);
      const auto c = hn::Mul(value, inv255);
      const auto opacity = hn::Mul(a0, c);
      color = hn::IfThenElse(active, hn::Add(color, hn::Mul(hn::Mul(transmittance, opacity), c)),
                             color);
      transmittance =
          hn::IfThenElse(active, hn::Mul(transmittance, hn::Sub(one, opacity)), transmittance);
      samples = hn::Add(samples, hn::IfThenElseZero(hn::RebindMask(di, active), one_i));
    }
    alignas(64) float color_out[kMaxLanes];
    alignas(64) int32_t samples_out[kMaxLanes];
    hn::Store(color, df, color_out);
    hn::Store(samples, di, samples_out);
    for (size_t l = 0; l < k; ++l) {
      out[first + l] = color_out[l];
      taken[first + l] = samples_out[l];
    }
  }
}

const char* PacketTarget() { return hwy::TargetName(HWY_TARGET); }

}  // namespace HWY_NAMESPACE
}  // namespace stereobs::render
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace stereobs::render {

HWY_EXPORT(CompositePackets);
HWY_EXPORT(PacketTarget);

void CompositePackets(const PacketVolume& volume, const VoxelRay* rays, size_t count, float alpha0,
                      float termination, float* out, int64_t* taken) {
  HWY_DYNAMIC_DISPATCH(CompositePackets)(volume, rays, count, alpha0, termination, out, taken);
}

const char* PacketTarget() { return HWY_DYNAMIC_DISPATCH(PacketTarget)(); }

}  // namespace stereobs::render
#endif
