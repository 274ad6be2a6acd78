// A stereo pair as pictures: 8-bit PNGs of each eye, side by side (cross-eyed and parallel
// viewing) and a red-cyan anaglyph.
#pragma once

#include <string>

#include "stereobs/core/image.h"

namespace stereobs::io {

// round(255 clip(scale (x - offset), 0, 1)): values as 8-bit gray.
Image<uint8_t> ToGray(const Image<float>& image, float scale = 1.0f, float offset = 0.0f);

// How a pair's values map to PNG gray levels: png = 255 scale (value - offset).
struct PngScale {
  float scale = 1.0f, offset = 0.0f;
};
// The pair's own range, [min, max] of both images, onto [0, 255]: for luminance in cd/m^2,
// which would be almost black relative to a bright display's Lmax.
PngScale OwnRange(const Image<float>& left, const Image<float>& right);

// Writes prefix + "left.png", "right.png", "side_by_side_cross.png" (right image on the left),
// "side_by_side_parallel.png" and "anaglyph.png" (red from the left eye, cyan from the right).
void WriteStereoPngs(const std::string& prefix, const Image<float>& left, const Image<float>& right,
                     float scale = 1.0f, float offset = 0.0f);

// An image as a float32 NPY of shape (height, width).
void WriteImageNpy(const std::string& path, const Image<float>& image);

}  // namespace stereobs::io
