#include "stereobs/io/stereo_images.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "stereobs/io/npy.h"
#include "stereobs/io/png.h"

namespace stereobs::io {
namespace {

// a | b side by side, as RGB.
std::vector<uint8_t> SideBySide(const Image<uint8_t>& a, const Image<uint8_t>& b) {
  const int64_t w = a.width(), h = a.height();
  std::vector<uint8_t> rgb(static_cast<size_t>(2 * w * h * 3));
  for (int64_t y = 0; y < h; ++y)
    for (int64_t x = 0; x < 2 * w; ++x) {
      const uint8_t g = x < w ? a(x, y) : b(x - w, y);
      for (int c = 0; c < 3; ++c) rgb[static_cast<size_t>((y * 2 * w + x) * 3 + c)] = g;
    }
  return rgb;
}

std::vector<uint8_t> Anaglyph(const Image<uint8_t>& left, const Image<uint8_t>& right) {
  std::vector<uint8_t> rgb(static_cast<size_t>(left.size() * 3));
  for (int64_t n = 0; n < left.size(); ++n) {
    rgb[static_cast<size_t>(3 * n)] = left.data()[n];
    rgb[static_cast<size_t>(3 * n + 1)] = right.data()[n];
    rgb[static_cast<size_t>(3 * n + 2)] = right.data()[n];
  }
  return rgb;
}

}  // namespace

Image<uint8_t> ToGray(const Image<float>& image, float scale, float offset) {
  Image<uint8_t> out(image.width(), image.height());
  for (int64_t n = 0; n < image.size(); ++n)
    out.data()[n] = static_cast<uint8_t>(
        std::lround(255.0f * std::clamp((image.data()[n] - offset) * scale, 0.0f, 1.0f)));
  return out;
}

PngScale OwnRange(const Image<float>& left, const Image<float>& right) {
  float lo = left.data()[0], hi = lo;
  for (const Image<float>* img : {&left, &right})
    for (int64_t n = 0; n < img->size(); ++n) {
      lo = std::min(lo, img->data()[n]);
      hi = std::max(hi, img->data()[n]);
    }
  return {hi > lo ? 1.0f / (hi - lo) : 1.0f, lo};
}

void WriteStereoPngs(const std::string& prefix, const Image<float>& left, const Image<float>& right,
                     float scale, float offset) {
  const Image<uint8_t> l = ToGray(left, scale, offset), r = ToGray(right, scale, offset);
  WritePngGray(prefix + "left.png", l);
  WritePngGray(prefix + "right.png", r);
  WritePngRgb(prefix + "side_by_side_cross.png", 2 * l.width(), l.height(), SideBySide(r, l));
  WritePngRgb(prefix + "side_by_side_parallel.png", 2 * l.width(), l.height(), SideBySide(l, r));
  WritePngRgb(prefix + "anaglyph.png", l.width(), l.height(), Anaglyph(l, r));
}

void WriteImageNpy(const std::string& path, const Image<float>& image) {
  WriteNpy(path, "<f4", {image.height(), image.width()}, image.data(),
           static_cast<size_t>(image.size()) * sizeof(float));
}

}  // namespace stereobs::io
