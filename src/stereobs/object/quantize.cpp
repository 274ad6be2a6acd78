// QuantizeGrayRow (volume.h) in SIMD lanes. Compiled once per SIMD target by Highway's
// foreach_target.h.
//
// Each lane computes y = x > 0 ? x : 0 (NaN to 0), y = y < 255 ? y : 255, then truncates
// y + 0.5: QuantizeGray's value for every x, since 0 and 255 map to themselves.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "stereobs/object/quantize.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep

#include <hwy/highway.h>

#include "stereobs/object/volume.h"

HWY_BEFORE_NAMESPACE();
namespace stereobs::object {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

int64_t Quantize(const double* in, int64_t n, uint8_t* out) {
  const hn::ScalableTag<double> d;
  const hn::Rebind<int32_t, decltype(d)> di;
  const hn::Rebind<uint8_t, decltype(d)> d8;
  const auto lanes = static_cast<int64_t>(hn::Lanes(d));
  const auto zero = hn::Zero(d), top = hn::Set(d, 255.0), half = hn::Set(d, 0.5);
  int64_t clipped = 0;
  int64_t v = 0;
  for (; v + lanes <= n; v += lanes) {
    const auto x = hn::LoadU(d, in + v);
    auto y = hn::IfThenElse(hn::Gt(x, zero), x, zero);
    y = hn::IfThenElse(hn::Lt(y, top), y, top);
    // Truncation toward zero of values in [0.5, 255.5].
    hn::StoreU(hn::DemoteTo(d8, hn::DemoteTo(di, hn::Add(y, half))), d8, out + v);
    clipped += static_cast<int64_t>(hn::CountTrue(d, hn::Or(hn::Lt(x, zero), hn::Gt(x, top))));
  }
  for (; v < n; ++v) {
    out[v] = QuantizeGray(in[v]);
    clipped += in[v] < 0.0 || in[v] > 255.0;
  }
  return clipped;
}

}  // namespace HWY_NAMESPACE
}  // namespace stereobs::object
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace stereobs::object {

HWY_EXPORT(Quantize);

int64_t QuantizeGrayRow(const double* in, int64_t n, uint8_t* out) {
  return HWY_DYNAMIC_DISPATCH(Quantize)(in, n, out);
}

}  // namespace stereobs::object
#endif
