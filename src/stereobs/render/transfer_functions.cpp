#include "stereobs/render/transfer_functions.h"

#include <algorithm>
#include <cmath>

#include "stereobs/core/check.h"

namespace stereobs::render {

TableTransfer::TableTransfer(std::vector<float> values, std::vector<float> colors,
                             std::vector<float> opacities)
    : values_(std::move(values)), colors_(std::move(colors)), opacities_(std::move(opacities)) {
  STEREOBS_CHECK(!values_.empty());
  STEREOBS_CHECK_EQ(values_.size(), colors_.size());
  STEREOBS_CHECK_EQ(values_.size(), opacities_.size());
  for (size_t i = 1; i < values_.size(); ++i) STEREOBS_CHECK_LT(values_[i - 1], values_[i]);
}

ColorOpacity TableTransfer::operator()(float v) const {
  if (v <= values_.front()) return {colors_.front(), opacities_.front()};
  if (v >= values_.back()) return {colors_.back(), opacities_.back()};
  const size_t i =
      static_cast<size_t>(std::upper_bound(values_.begin(), values_.end(), v) - values_.begin());
  const float w = (v - values_[i - 1]) / (values_[i] - values_[i - 1]);
  return {colors_[i - 1] + w * (colors_[i] - colors_[i - 1]),
          opacities_[i - 1] + w * (opacities_[i] - opacities_[i - 1])};
}

OpacityCorrected::OpacityCorrected(std::shared_ptr<const TransferFunction> inner, double step,
                                   double reference_step)
    : inner_(std::move(inner)), exponent_(step / reference_step) {
  STEREOBS_CHECK(step > 0 && reference_step > 0);
}

ColorOpacity OpacityCorrected::operator()(float v) const {
  ColorOpacity co = (*inner_)(v);
  co.opacity = static_cast<float>(1.0 - std::pow(1.0 - static_cast<double>(co.opacity), exponent_));
  return co;
}

}  // namespace stereobs::render
