// 8-bit PNG images (libpng): grayscale and RGB, row 0 at the top.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "stereobs/core/image.h"

namespace stereobs::io {

void WritePngGray(const std::string& path, const Image<uint8_t>& image);
// rgb holds width * height * 3 bytes, row by row.
void WritePngRgb(const std::string& path, int64_t width, int64_t height,
                 const std::vector<uint8_t>& rgb);

// Reads back an 8-bit grayscale or RGB PNG: channels is 1 or 3.
struct PngData {
  int64_t width = 0, height = 0;
  int channels = 0;
  std::vector<uint8_t> pixels;
};
PngData ReadPng(const std::string& path);

}  // namespace stereobs::io
