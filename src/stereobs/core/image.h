// A 2D image, row-major with row 0 at the top (as on a screen): index = x + width * y.
//
// An image may be a window of a larger frame (observers render only the pixels they read): it
// then knows where its pixel (0, 0) sits in the frame and the frame's size, so that the display
// (row parity, per-pixel noise) and the observers (regions of interest in frame coordinates)
// need no offsets passed beside it.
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
      : width_(width),
        height_(height),
        frame_width_(width),
        frame_height_(height),
        data_(static_cast<size_t>(width * height), fill) {
    STEREOBS_CHECK(width >= 0 && height >= 0);
  }

  // Marks this image as the window of a frame_width x frame_height frame whose pixel (x0, y0)
  // is this image's pixel (0, 0).
  void PlaceIn(int64_t x0, int64_t y0, int64_t frame_width, int64_t frame_height) {
    STEREOBS_CHECK(x0 >= 0 && y0 >= 0 && x0 + width_ <= frame_width &&
                   y0 + height_ <= frame_height);
    x0_ = x0, y0_ = y0, frame_width_ = frame_width, frame_height_ = frame_height;
  }

  int64_t width() const { return width_; }
  int64_t height() const { return height_; }
  // Where pixel (0, 0) sits in the frame, and the frame's size: 0, 0 and this image's own size
  // unless PlaceIn said otherwise.
  int64_t x0() const { return x0_; }
  int64_t y0() const { return y0_; }
  int64_t frame_width() const { return frame_width_; }
  int64_t frame_height() const { return frame_height_; }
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
  int64_t x0_ = 0, y0_ = 0, frame_width_ = 0, frame_height_ = 0;
  std::vector<T> data_;
};

}  // namespace stereobs
