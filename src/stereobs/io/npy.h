// NumPy .npy files (format version 1.0 written; 1.0, 2.0 and 3.0 read), little-endian, C order.
// A volume of extent (nx, ny, nz) is stored with shape (nz, ny, nx), so that numpy's a[k, j, i]
// is voxel (i, j, k).
//
//   WriteNpy("g.npy", volume);
//   NpyArray a = ReadNpy("g.npy");   // a.dtype == "<f4", a.shape == {nz, ny, nx}
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "stereobs/core/grid.h"

namespace stereobs::io {

struct NpyArray {
  std::string dtype;           // numpy descr: "|u1", "<f4", "<f8", "<i2", "<u2", "<i4"
  std::vector<int64_t> shape;  // C order
  std::vector<uint8_t> bytes;  // the raw little-endian data

  int64_t Count() const;
  // The elements converted to double; any supported dtype.
  std::vector<double> ToDoubles() const;
};

NpyArray ReadNpy(const std::string& path);
void WriteNpy(const std::string& path, const std::string& dtype, const std::vector<int64_t>& shape,
              const void* data, size_t bytes);

template <typename T>
void WriteNpy(const std::string& path, const Grid3<T>& grid);
// A 1D or 2D array of doubles.
void WriteNpy(const std::string& path, const std::vector<double>& values,
              const std::vector<int64_t>& shape);

// The numpy descr of a C++ element type.
template <typename T>
std::string NpyDtype();

}  // namespace stereobs::io
