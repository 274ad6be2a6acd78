// A stereo pair as pictures: 8-bit PNGs of each eye, side by side (cross-eyed and parallel
// viewing) and a red-cyan anaglyph.
#pragma once

#include <string>

#include "stereobs/core/image.h"

namespace stereobs::io {

// round(255 clip(scale x, 0, 1)): rendered values as a display shows them.
Image<uint8_t> ToGray(const Image<float>& image, float scale = 1.0f);

// Writes prefix + "left.png", "right.png", "side_by_side_cross.png" (right image on the left),
// "side_by_side_parallel.png" and "anaglyph.png" (red from the left eye, cyan from the right).
void WriteStereoPngs(const std::string& prefix, const Image<float>& left, const Image<float>& right,
                     float scale = 1.0f);

// An image as a float32 NPY of shape (height, width).
void WriteImageNpy(const std::string& path, const Image<float>& image);

}  // namespace stereobs::io
