// A 2D image, row-major with row 0 at the top (as on a screen): index = x + width * y.
#pragma once

#include <cstdint>
#include <vector>

#include "stereobs/core/check.h"

namespace stereobs {

template <typename T>
class Image {
 public:
  Image() = default;
  Image(int64_t width, int64_t height, T fill = T{})
      : width_(width), height_(height), data_(static_cast<size_t>(width * height), fill) {
    STEREOBS_CHECK(width >= 0 && height >= 0);
  }

  int64_t width() const { return width_; }
  int64_t height() const { return height_; }
  int64_t size() const { return static_cast<int64_t>(data_.size()); }
  T& operator()(int64_t x, int64_t y) {
    STEREOBS_DCHECK(x >= 0 && x < width_ && y >= 0 && y < height_);
    return data_[static_cast<size_t>(x + width_ * y)];
  }
  const T& operator()(int64_t x, int64_t y) const {
    STEREOBS_DCHECK(x >= 0 && x < width_ && y >= 0 && y < height_);
    return data_[static_cast<size_t>(x + width_ * y)];
  }
  T* data() { return data_.data(); }
  const T* data() const { return data_.data(); }
  bool operator==(const Image&) const = default;

 private:
  int64_t width_ = 0, height_ = 0;
  std::vector<T> data_;
};

}  // namespace stereobs
