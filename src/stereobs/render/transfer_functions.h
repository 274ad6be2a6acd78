// The transfer functions: the paper's, a piecewise-linear table, and opacity correction for the
// step size.
#pragma once

#include <memory>
#include <vector>

#include "stereobs/render/transfer_function.h"

namespace stereobs::render {

// The paper's: c = v / 255, alpha = alpha0 v / 255 (alpha0 = 0.05).
class PaperTransfer final : public TransferFunction {
 public:
  explicit PaperTransfer(float alpha0) : alpha0_(alpha0) {}
  ColorOpacity operator()(float v) const override {
    const float c = v * (1.0f / 255.0f);
    return {c, alpha0_ * c};
  }
  std::string Name() const override { return "paper"; }
  std::optional<float> GrayRampOpacity() const override { return alpha0_; }
  float alpha0() const { return alpha0_; }

 private:
  float alpha0_;
};

// Color and opacity interpolated linearly between control points (v_i, c_i, alpha_i), v_i
// increasing; constant beyond the first and last point.
class TableTransfer final : public TransferFunction {
 public:
  TableTransfer(std::vector<float> values, std::vector<float> colors, std::vector<float> opacities);
  ColorOpacity operator()(float v) const override;
  std::string Name() const override { return "table"; }

 private:
  std::vector<float> values_, colors_, opacities_;
};

// alpha' = 1 - (1 - alpha)^(step / reference_step): the opacity the inner function gives per
// reference_step, accumulated over a sample spacing of `step`.
class OpacityCorrected final : public TransferFunction {
 public:
  OpacityCorrected(std::shared_ptr<const TransferFunction> inner, double step,
                   double reference_step);
  ColorOpacity operator()(float v) const override;
  std::string Name() const override { return inner_->Name() + " (opacity corrected)"; }

 private:
  std::shared_ptr<const TransferFunction> inner_;
  double exponent_;
};

}  // namespace stereobs::render
