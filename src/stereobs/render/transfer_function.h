// A transfer function maps a sampled gray level v (0..255) to a color and an opacity.
#pragma once

#include <optional>
#include <string>

namespace stereobs::render {

struct ColorOpacity {
  float color;    // in [0, 1]
  float opacity;  // alpha, in [0, 1]
};

class TransferFunction {
 public:
  virtual ~TransferFunction() = default;
  virtual ColorOpacity operator()(float v) const = 0;
  virtual std::string Name() const = 0;
  // alpha0 when this function is the gray ramp c = v / 255, alpha = alpha0 c exactly (the
  // paper's), which the ray caster's fast kernels compute inline; none otherwise.
  virtual std::optional<float> GrayRampOpacity() const { return std::nullopt; }
};

}  // namespace stereobs::render
