// BlobExponents (backgrounds.h) in SIMD lanes. Compiled once per SIMD target by Highway's
// foreach_target.h. Each lane performs ClusteredLumpyBackground::FastProfile's float operations
// before its exponential, in their order (no fused multiply-add), for Bochud's beta = 1/2.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "stereobs/object/blob_rows.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep

#include <hwy/highway.h>

#include "stereobs/object/backgrounds.h"

HWY_BEFORE_NAMESPACE();
namespace stereobs::object {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

void Exponents(const BlobRow& row, const float* dx, int64_t n, float* exponent) {
  const hn::ScalableTag<float> d;
  const auto lanes = static_cast<int64_t>(hn::Lanes(d));
  const auto fu = hn::Set(d, row.fu), fv = hn::Set(d, row.fv), fw = hn::Set(d, row.fw);
  const auto r0 = hn::Set(d, row.r[0]), r1 = hn::Set(d, row.r[1]), r2 = hn::Set(d, row.r[2]);
  const auto i0 = hn::Set(d, row.inverse_length[0]), i1 = hn::Set(d, row.inverse_length[1]),
             i2 = hn::Set(d, row.inverse_length[2]);
  const auto minus_alpha = hn::Set(d, -row.alpha), zero = hn::Zero(d);
  auto lane = [&](hn::Vec<decltype(d)> x) {
    const auto a = hn::Add(fu, hn::Mul(r0, x)), b = hn::Add(fv, hn::Mul(r1, x)),
               c = hn::Add(fw, hn::Mul(r2, x));
    const auto rho2 = hn::Add(hn::Add(hn::Mul(a, a), hn::Mul(b, b)), hn::Mul(c, c));
    const auto rho = hn::Sqrt(rho2);
    const auto xa = hn::Mul(a, i0), yb = hn::Mul(b, i1), zc = hn::Mul(c, i2);
    const auto t = hn::Add(hn::Add(hn::Mul(xa, xa), hn::Mul(yb, yb)), hn::Mul(zc, zc));
    // At the centre (rho2 = 0) the profile is 1, which is exp(-alpha 0).
    const auto scaled = hn::IfThenElse(hn::Eq(rho2, zero), zero, hn::Sqrt(hn::Div(t, rho)));
    return hn::Mul(minus_alpha, scaled);
  };
  int64_t i = 0;
  for (; i + lanes <= n; i += lanes) hn::StoreU(lane(hn::LoadU(d, dx + i)), d, exponent + i);
  if (i < n) {
    constexpr size_t kMaxLanes = HWY_MAX_BYTES / sizeof(float);
    alignas(64) float in[kMaxLanes] = {}, out[kMaxLanes];
    for (int64_t l = 0; l < n - i; ++l) in[l] = dx[i + l];
    hn::Store(lane(hn::Load(d, in)), d, out);
    for (int64_t l = 0; l < n - i; ++l) exponent[i + l] = out[l];
  }
}

}  // namespace HWY_NAMESPACE
}  // namespace stereobs::object
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace stereobs::object {

HWY_EXPORT(Exponents);

void BlobExponents(const BlobRow& row, const float* dx, int64_t n, float* exponent) {
  HWY_DYNAMIC_DISPATCH(Exponents)(row, dx, n, exponent);
}

}  // namespace stereobs::object
#endif
