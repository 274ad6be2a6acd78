#include "stereobs/io/png.h"

#include <png.h>

#include <csetjmp>
#include <cstdio>
#include <vector>

#include "stereobs/core/check.h"
#include "stereobs/core/error.h"
#include "stereobs/io/atomic_file.h"

namespace stereobs::io {
namespace {

// `bit_depth` 8 or 16 (16-bit samples big-endian, as PNG stores them).
void Write(const std::string& path, int64_t width, int64_t height, int color_type, int channels,
           const uint8_t* pixels, int bit_depth = 8) {
  STEREOBS_CHECK(width > 0 && height > 0);
  AtomicFile file(path);
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) {
    png_destroy_write_struct(&png, &info);
    throw Error("cannot create a PNG writer for '" + path + "'");
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw Error("error writing '" + path + "' (disk full?)");
  }
  png_init_io(png, file.stream());
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height),
               bit_depth, color_type, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  const int64_t row_bytes = width * channels * (bit_depth / 8);
  for (int64_t y = 0; y < height; ++y) png_write_row(png, pixels + y * row_bytes);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  file.Commit();
}

}  // namespace

void WritePngGray(const std::string& path, const Image<uint8_t>& image) {
  Write(path, image.width(), image.height(), PNG_COLOR_TYPE_GRAY, 1, image.data());
}

void WritePngGray16(const std::string& path, const Image<uint16_t>& image) {
  std::vector<uint8_t> bytes(static_cast<size_t>(image.width() * image.height()) * 2);
  for (int64_t i = 0; i < image.width() * image.height(); ++i) {
    const uint16_t v = image.data()[i];
    bytes[2 * i] = static_cast<uint8_t>(v >> 8);
    bytes[2 * i + 1] = static_cast<uint8_t>(v & 0xff);
  }
  Write(path, image.width(), image.height(), PNG_COLOR_TYPE_GRAY, 1, bytes.data(), 16);
}

void WritePngRgb(const std::string& path, int64_t width, int64_t height,
                 const std::vector<uint8_t>& rgb) {
  STEREOBS_CHECK_EQ(static_cast<int64_t>(rgb.size()), width * height * 3);
  Write(path, width, height, PNG_COLOR_TYPE_RGB, 3, rgb.data());
}

}  // namespace stereobs::io
