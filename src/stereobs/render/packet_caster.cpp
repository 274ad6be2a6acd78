// Compiled once per SIMD target by Highway's foreach_target.h.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "stereobs/render/packet_caster.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep

#include <hwy/cache_control.h>
#include <hwy/highway.h>

#include <algorithm>
#include <limits>
#include <type_traits>

#include "stereobs/core/parallel.h"

#include "stereobs/render/packet_caster.h"

HWY_BEFORE_NAMESPACE();
namespace stereobs::render {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// Corner words [begin, end) of an 8-bit padded volume (CornerWords in packet_caster.h): word p
// holds the bytes of voxels p, p + sz, p + sy and p + sy + sz, in that order.
void BuildCornerWords(const uint8_t* data, size_t begin, size_t end, int64_t sy, int64_t sz,
                      uint32_t* words) {
  const hn::ScalableTag<uint8_t> d8;
  const size_t lanes = hn::Lanes(d8);
  const size_t y = static_cast<size_t>(sy), z = static_cast<size_t>(sz);
  uint8_t* out = reinterpret_cast<uint8_t*>(words);
  size_t p = begin;
  for (; p + lanes <= end; p += lanes) {
    hn::StoreInterleaved4(hn::LoadU(d8, data + p), hn::LoadU(d8, data + p + z),
                          hn::LoadU(d8, data + p + y), hn::LoadU(d8, data + p + y + z), d8,
                          out + 4 * p);
  }
  for (; p < end; ++p) {
    out[4 * p] = data[p];
    out[4 * p + 1] = data[p + z];
    out[4 * p + 2] = data[p + y];
    out[4 * p + 3] = data[p + y + z];
  }
}

// Whole floats well inside the int32 range to int32. Highway's ConvertTo also saturates values
// out of range, four more instructions per conversion on x86 that these never need.
template <class DI, class VF>
HWY_INLINE hn::Vec<DI> WholeToInt(DI di, VF v) {
#if HWY_ARCH_X86 && HWY_TARGET <= HWY_AVX3
  (void)di;
  return hn::Vec<DI>{_mm512_cvttps_epi32(v.raw)};
#elif HWY_ARCH_X86 && HWY_TARGET == HWY_AVX2
  (void)di;
  return hn::Vec<DI>{_mm256_cvttps_epi32(v.raw)};
#elif HWY_ARCH_X86 && (HWY_TARGET == HWY_SSE4 || HWY_TARGET == HWY_SSSE3)
  (void)di;
  return hn::Vec<DI>{_mm_cvttps_epi32(v.raw)};
#else
  return hn::ConvertTo(di, v);
#endif
}

void CompositePackets(const PacketVolume& volume, const VoxelRay* rays, size_t count, float alpha0,
                      float termination, float* out, int64_t* taken) {
  const hn::ScalableTag<float> df;
  const hn::RebindToSigned<decltype(df)> di;
  const hn::RebindToUnsigned<decltype(df)> du;
#if HWY_TARGET != HWY_SCALAR
  const hn::Half<decltype(di)> dh;                  // half the offsets...
  const hn::Repartition<int64_t, decltype(di)> dl;  // ...widened to 64 bits
  const hn::Repartition<uint64_t, decltype(di)> dq;
  const uint64_t* base = reinterpret_cast<const uint64_t*>(volume.words);
#endif
  constexpr size_t kMaxLanes = HWY_MAX_BYTES / sizeof(float);
  const size_t lanes = hn::Lanes(df);
  const auto one = hn::Set(df, 1.0f);
  const auto one_i = hn::Set(di, 1);
#if HWY_TARGET == HWY_SCALAR
  const auto byte = hn::Set(du, 0xFF);
#endif
  const auto inv255 = hn::Set(df, 1.0f / 255.0f);
  const auto a0 = hn::Set(df, alpha0);
  const auto threshold = hn::Set(df, termination);
  const auto sy = hn::Set(di, volume.sy), sz = hn::Set(di, volume.sz);
  const auto shift = hn::Set(di, volume.shift);
  constexpr int32_t kAhead = 16;  // steps: four voxels at the default step
  const auto ahead = hn::Set(di, kAhead);
  alignas(64) int32_t next[kMaxLanes];
#if HWY_TARGET != HWY_SCALAR
  // Byte shuffles that move byte b of each 32-bit lane to its lowest byte and clear the rest
  // (indices are within each 16-byte block; 0x80 gives zero).
  const hn::Repartition<uint8_t, decltype(du)> d8;
  alignas(64) uint8_t picks[4][HWY_MAX_BYTES];
  for (size_t b = 0; b < 4; ++b)
    for (size_t i = 0; i < hn::Lanes(d8); ++i)
      picks[b][i] = i % 4 == 0 ? static_cast<uint8_t>(i % 16 + b) : uint8_t{0x80};
  const decltype(hn::Load(d8, picks[0])) pick[4] = {hn::Load(d8, picks[0]), hn::Load(d8, picks[1]),
                                                    hn::Load(d8, picks[2]), hn::Load(d8, picks[3])};
#endif
  // The word of the cell whose first corner is voxel (i, j, k) = (fu, fv, fw).
  auto word_offset = [&](auto fu, auto fv, auto fw) {
    return hn::Add(shift, hn::Add(WholeToInt(di, fu), hn::Add(hn::Mul(sy, WholeToInt(di, fv)),
                                                              hn::Mul(sz, WholeToInt(di, fw)))));
  };

  for (size_t first = 0; first < count; first += lanes) {
    const size_t k = std::min(lanes, count - first);
    alignas(64) float u0[kMaxLanes] = {}, v0[kMaxLanes] = {}, w0[kMaxLanes] = {};
    alignas(64) float du0[kMaxLanes] = {}, dv0[kMaxLanes] = {}, dw0[kMaxLanes] = {};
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
    alignas(64) int32_t reads_in[kMaxLanes];
    alignas(64) float transmittance_in[kMaxLanes];
    int32_t shortest = std::numeric_limits<int32_t>::max();
    for (size_t l = 0; l < lanes; ++l) {
      const bool ray = l < k && rays[first + l].n > 0;
      const VoxelRay& r = ray ? rays[first + l] : *valid;
      u0[l] = r.u, v0[l] = r.v, w0[l] = r.w, du0[l] = r.du, dv0[l] = r.dv, dw0[l] = r.dw;
      samples_in[l] = ray ? static_cast<int32_t>(r.n) : 0;
      reads_in[l] = static_cast<int32_t>(r.n);  // the samples whose reads are in the volume
      shortest = std::min(shortest, reads_in[l]);
      // A lane without a ray starts without light (NaN compares false): never active.
      transmittance_in[l] = ray ? 1.0f : std::numeric_limits<float>::quiet_NaN();
    }
    const auto U0 = hn::Load(df, u0), V0 = hn::Load(df, v0), W0 = hn::Load(df, w0);
    const auto DU = hn::Load(df, du0), DV = hn::Load(df, dv0), DW = hn::Load(df, dw0);
    const auto n = hn::Load(di, samples_in);
    const auto clamp_m = hn::Sub(hn::Load(di, reads_in), one_i);
    auto color = hn::Zero(df), transmittance = hn::Load(df, transmittance_in);
    auto samples = hn::Zero(di);
    // One step of every lane; false once no lane is active. Until the shortest ray's last
    // sample (`tail` false) every lane has a sample to read; after it, finished lanes read their
    // last sample again, so every read stays inside the volume.
    auto step = [&](int32_t m, auto tail) {
      const auto M = hn::Set(di, m);
      // Lane active while it has samples left and light left: as the scalar loop's `done`.
      auto active = hn::Ge(transmittance, threshold);
      if constexpr (decltype(tail)::value)
        active = hn::And(hn::RebindMask(df, hn::Lt(M, n)), active);
      if (hn::AllFalse(df, active)) return false;
      const auto fm = decltype(tail)::value ? hn::ConvertTo(df, hn::Min(M, clamp_m))
                                            : hn::Set(df, static_cast<float>(m));
      const auto u = hn::Add(U0, hn::Mul(fm, DU));
      const auto v = hn::Add(V0, hn::Mul(fm, DV));
      const auto w = hn::Add(W0, hn::Mul(fm, DW));
      const auto fu = hn::Floor(u), fv = hn::Floor(v), fw = hn::Floor(w);
      const auto ax = hn::Sub(u, fu), ay = hn::Sub(v, fv), az = hn::Sub(w, fw);
      // In bytes, for the reads below.
      const auto bytes = hn::ShiftLeft<2>(word_offset(fu, fv, fw));
      // The reads scatter over the volume along the rays, where the processor cannot guess the
      // next ones: every fourth step, ask for the cache lines of the cells kAhead steps on
      // (a few lanes suffice: neighbouring rays share lines).
      if ((m & 3) == 0) {
        const auto fa = hn::ConvertTo(df, hn::Min(hn::Add(M, ahead), clamp_m));
        hn::Store(word_offset(hn::Floor(hn::Add(U0, hn::Mul(fa, DU))),
                              hn::Floor(hn::Add(V0, hn::Mul(fa, DV))),
                              hn::Floor(hn::Add(W0, hn::Mul(fa, DW)))),
                  di, next);
        for (size_t l = 0; l < lanes; l += 4) hwy::Prefetch(volume.words + next[l]);
        hwy::Prefetch(volume.words + next[lanes - 1] + 2);
      }
      // One 8-byte read per lane at the cell's word gives its eight corners: the low four bytes
      // at x, the high four at x + 1.
#if HWY_TARGET == HWY_SCALAR
      const auto x0 = hn::GatherOffset(du, volume.words, bytes);
      const auto x1 = hn::GatherOffset(du, volume.words, hn::Add(bytes, hn::Set(di, 4)));
#else
#if HWY_ARCH_X86 && HWY_TARGET <= HWY_AVX3
      // AVX-512 reads 64-bit lanes at 32-bit offsets directly.
      const hn::Vec512<uint64_t> lower{
          _mm512_i32gather_epi64(hn::LowerHalf(dh, bytes).raw, base, 1)};
      const hn::Vec512<uint64_t> upper{
          _mm512_i32gather_epi64(hn::UpperHalf(dh, bytes).raw, base, 1)};
#else
      const auto lower = hn::GatherOffset(dq, base, hn::PromoteTo(dl, hn::LowerHalf(dh, bytes)));
      const auto upper = hn::GatherOffset(dq, base, hn::PromoteTo(dl, hn::UpperHalf(dh, bytes)));
#endif
      const auto x0 = hn::ConcatEven(du, hn::BitCast(du, upper), hn::BitCast(du, lower));
      const auto x1 = hn::ConcatOdd(du, hn::BitCast(du, upper), hn::BitCast(du, lower));
#endif
      // Byte b of every 32-bit lane, as a float.
      auto corner = [&](decltype(x0) x, auto which) {
        constexpr int b = decltype(which)::value;
#if HWY_TARGET == HWY_SCALAR
        if constexpr (b == 3)
          return hn::ConvertTo(df, hn::BitCast(di, hn::ShiftRight<24>(x)));
        else
          return hn::ConvertTo(df, hn::BitCast(di, hn::And(hn::ShiftRight<8 * b>(x), byte)));
#else
        return hn::ConvertTo(df,
                             hn::BitCast(di, hn::TableLookupBytesOr0(hn::BitCast(d8, x), pick[b])));
#endif
      };
      using B0 = std::integral_constant<int, 0>;
      using B1 = std::integral_constant<int, 1>;
      using B2 = std::integral_constant<int, 2>;
      using B3 = std::integral_constant<int, 3>;
      auto lerp = [](decltype(u) a, decltype(u) b, decltype(u) t) {
        return hn::Add(a, hn::Mul(t, hn::Sub(b, a)));
      };
      // The scalar Trilinear's order: along x at (y, z), (y + 1, z), (y, z + 1), (y + 1, z + 1).
      const auto c00 = lerp(corner(x0, B0{}), corner(x1, B0{}), ax);
      const auto c10 = lerp(corner(x0, B2{}), corner(x1, B2{}), ax);
      const auto c01 = lerp(corner(x0, B1{}), corner(x1, B1{}), ax);
      const auto c11 = lerp(corner(x0, B3{}), corner(x1, B3{}), ax);
      const auto value = lerp(lerp(c00, c10, ay), lerp(c01, c11, ay), az);
      const auto c = hn::Mul(value, inv255);
      const auto opacity = hn::Mul(a0, c);
      color = hn::IfThenElse(active, hn::Add(color, hn::Mul(hn::Mul(transmittance, opacity), c)),
                             color);
      transmittance =
          hn::IfThenElse(active, hn::Mul(transmittance, hn::Sub(one, opacity)), transmittance);
      samples = hn::IfThenElse(hn::RebindMask(di, active), hn::Add(M, one_i), samples);
      return true;
    };
    int32_t m = 0;
    bool more = true;
    for (; more && m < shortest; ++m) more = step(m, std::false_type{});
    for (; more; ++m) more = step(m, std::true_type{});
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

// ToVoxelRay(PixelRay(...)) in lanes of doubles, with the same operations in the same order
// (std::max(a, b) is a < b ? b : a, std::min(a, b) is b < a ? b : a).
void SetUpRays(const RaySetup& s, int64_t x0, int64_t y, size_t count, VoxelRay* out) {
  const hn::ScalableTag<double> dd;
  constexpr size_t kMaxLanes = HWY_MAX_BYTES / sizeof(double);
  const size_t lanes = hn::Lanes(dd);
  alignas(64) double iota[kMaxLanes];
  for (size_t l = 0; l < lanes; ++l) iota[l] = static_cast<double>(l);
  const auto half = hn::Set(dd, 0.5), one = hn::Set(dd, 1.0), two = hn::Set(dd, 2.0);
  const auto zero = hn::Zero(dd);
  const double py = static_cast<double>(y) + 0.5;
  const double dy = (1.0 - 2.0 * py / s.height) / s.y_scale;  // the same for the whole row
  const auto DY = hn::Set(dd, dy);
  for (size_t first = 0; first < count; first += lanes) {
    const size_t k = std::min(lanes, count - first);
    // Pixel x + 0.5 is exact for any pixel a camera has.
    const auto px =
        hn::Add(hn::Set(dd, static_cast<double>(x0 + static_cast<int64_t>(first)) + 0.5),
                hn::Load(dd, iota));
    const auto ndc_x = hn::Sub(hn::Div(hn::Mul(two, px), hn::Set(dd, s.width)), one);
    const auto dx = hn::Div(hn::Sub(ndc_x, hn::Set(dd, s.ndc_shift)), hn::Set(dd, s.x_scale));
    const auto length =
        hn::Sqrt(hn::Add(hn::Add(hn::Mul(dx, dx), hn::Mul(DY, DY)), hn::Mul(one, one)));
    const auto inv_length = hn::Div(one, length);
    const decltype(dx) d[3] = {hn::Mul(dx, inv_length), hn::Mul(DY, inv_length),
                               hn::Mul(one, inv_length)};
    auto enter = zero, exit = hn::Set(dd, std::numeric_limits<double>::infinity());
    auto bad = hn::Lt(zero, zero);  // lanes the scalar functions must take
    for (int a = 0; a < 3; ++a) {
      const auto o = hn::Set(dd, s.eye[a]);
      bad = hn::Or(bad, hn::Eq(d[a], zero));
      const auto inv = hn::Div(one, d[a]);
      const auto t0 = hn::Mul(hn::Sub(hn::Set(dd, -s.n[a] / 2), o), inv);
      const auto t1 = hn::Mul(hn::Sub(hn::Set(dd, s.n[a] / 2), o), inv);
      const auto swap = hn::Gt(t0, t1);
      const auto lo = hn::IfThenElse(swap, t1, t0), hi = hn::IfThenElse(swap, t0, t1);
      enter = hn::IfThenElse(hn::Lt(enter, lo), lo, enter);
      exit = hn::IfThenElse(hn::Lt(hi, exit), hi, exit);
      bad = hn::Or(bad, hn::Not(hn::IsFinite(lo)));
      bad = hn::Or(bad, hn::Not(hn::IsFinite(hi)));
    }
    const auto hit = hn::Not(hn::Gt(enter, exit));
    // SampleCount: the m >= 0 with (m + 1/2) step < chord.
    const auto step = hn::Set(dd, s.step);
    const auto q = hn::Sub(hn::Div(hn::Sub(exit, enter), step), half);
    const auto samples = hn::IfThenElse(hn::And(hit, hn::Gt(q, zero)), hn::Ceil(q), zero);
    const auto t = hn::Add(enter, hn::Mul(half, step));
    alignas(64) double pos[3][kMaxLanes], dir[3][kMaxLanes], count_out[kMaxLanes];
    alignas(64) float posf[3][kMaxLanes], dirf[3][kMaxLanes];
    for (int a = 0; a < 3; ++a) {
      const auto p = hn::Sub(
          hn::Add(hn::Add(hn::Set(dd, s.eye[a]), hn::Mul(d[a], t)), hn::Set(dd, s.n[a] / 2)), half);
      hn::Store(p, dd, pos[a]);
      hn::Store(hn::Mul(d[a], step), dd, dir[a]);
    }
    hn::Store(samples, dd, count_out);
    for (size_t l = 0; l < k; ++l)
      for (int a = 0; a < 3; ++a) {
        posf[a][l] = static_cast<float>(pos[a][l]);
        dirf[a][l] = static_cast<float>(dir[a][l]);
      }
    alignas(64) uint8_t bad_lanes[kMaxLanes] = {};
    alignas(64) uint8_t hit_lanes[kMaxLanes] = {};
    hn::StoreMaskBits(dd, bad, bad_lanes);
    hn::StoreMaskBits(dd, hit, hit_lanes);
    for (size_t l = 0; l < k; ++l) {
      VoxelRay& r = out[first + l];
      const bool lane_bad = (bad_lanes[l / 8] >> (l % 8)) & 1;
      const bool lane_hit = (hit_lanes[l / 8] >> (l % 8)) & 1;
      if (lane_bad) {
        r = VoxelRay{};
        r.n = -1;  // the caller sets it up with the scalar functions
      } else if (!lane_hit) {
        r = VoxelRay{};
      } else {
        r.u = posf[0][l], r.v = posf[1][l], r.w = posf[2][l];
        r.du = dirf[0][l], r.dv = dirf[1][l], r.dw = dirf[2][l];
        r.n = static_cast<int64_t>(count_out[l]);
      }
    }
  }
}

const char* PacketTarget() { return hwy::TargetName(HWY_TARGET); }

}  // namespace HWY_NAMESPACE
}  // namespace stereobs::render
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace stereobs::render {

HWY_EXPORT(BuildCornerWords);
HWY_EXPORT(CompositePackets);
HWY_EXPORT(SetUpRays);
HWY_EXPORT(PacketTarget);

std::vector<uint32_t, LargeAllocator<uint32_t>> CornerWords(const PaddedGrid<uint8_t>& grid) {
  const int64_t sy = grid.extent.nx + 2, sz = sy * (grid.extent.ny + 2);
  const size_t size = grid.data.size();
  // Words whose four bytes all exist; the last ones reach past the volume, and no cell a ray
  // samples starts there. One word more for the 8-byte read at the last word.
  const size_t full = size > static_cast<size_t>(sy + sz) ? size - static_cast<size_t>(sy + sz) : 0;
  std::vector<uint32_t, LargeAllocator<uint32_t>> words(size + 1);
  std::fill(words.begin() + static_cast<ptrdiff_t>(full), words.end(), 0u);
  constexpr size_t kChunk = size_t{1} << 16;
  ParallelFor(0, static_cast<int64_t>((full + kChunk - 1) / kChunk), [&](int64_t chunk) {
    const size_t begin = static_cast<size_t>(chunk) * kChunk;
    HWY_DYNAMIC_DISPATCH(BuildCornerWords)
    (grid.data.data(), begin, std::min(full, begin + kChunk), sy, sz, words.data());
  });
  return words;
}

void CompositePackets(const PacketVolume& volume, const VoxelRay* rays, size_t count, float alpha0,
                      float termination, float* out, int64_t* taken) {
  HWY_DYNAMIC_DISPATCH(CompositePackets)(volume, rays, count, alpha0, termination, out, taken);
}

RaySetup RaySetupFor(const Camera& camera, const Extent3& e, double step) {
  const Mat4& m = camera.projection();
  return {{camera.eye().x, camera.eye().y, camera.eye().z},
          static_cast<double>(camera.width()),
          static_cast<double>(camera.height()),
          m.m[0][0],
          m.m[1][1],
          m.m[2][0],
          {static_cast<double>(e.nx), static_cast<double>(e.ny), static_cast<double>(e.nz)},
          step};
}

void SetUpRays(const RaySetup& setup, int64_t x0, int64_t y, size_t count, VoxelRay* out) {
  HWY_DYNAMIC_DISPATCH(SetUpRays)(setup, x0, y, count, out);
}

const char* PacketTarget() { return HWY_DYNAMIC_DISPATCH(PacketTarget)(); }

}  // namespace stereobs::render
#endif
