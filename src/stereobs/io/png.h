// PNG images (libpng): 8-bit grayscale and RGB, and 16-bit grayscale; row 0 at the top.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "stereobs/core/image.h"

namespace stereobs::io {

void WritePngGray(const std::string& path, const Image<uint8_t>& image);
void WritePngGray16(const std::string& path, const Image<uint16_t>& image);
// rgb holds width * height * 3 bytes, row by row.
void WritePngRgb(const std::string& path, int64_t width, int64_t height,
                 const std::vector<uint8_t>& rgb);

}  // namespace stereobs::io
