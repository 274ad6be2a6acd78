// A transfer function maps a sampled gray level v (0..255) to a color and an opacity.
#pragma once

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
};

}  // namespace stereobs::render
