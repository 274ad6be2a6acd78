#include "stereobs/io/nifti.h"

#include <nifti1_io.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>

#include "stereobs/core/check.h"
#include "stereobs/core/error.h"
#include "stereobs/core/files.h"
#include "stereobs/core/memory.h"
#include "stereobs/io/atomic_file.h"

namespace stereobs::io {
namespace {

struct NiftiDeleter {
  void operator()(nifti_image* nim) const { nifti_image_free(nim); }
};
using NiftiPtr = std::unique_ptr<nifti_image, NiftiDeleter>;

template <typename T>
int DatatypeOf();
template <>
int DatatypeOf<uint8_t>() {
  return DT_UINT8;
}
template <>
int DatatypeOf<float>() {
  return DT_FLOAT32;
}
template <>
int DatatypeOf<double>() {
  return DT_FLOAT64;
}

template <typename T>
void Convert(const void* data, size_t n, double* out) {
  const T* in = static_cast<const T*>(data);
  for (size_t i = 0; i < n; ++i) out[i] = static_cast<double>(in[i]);
}

}  // namespace

template <typename T>
void WriteNifti(const std::string& path, const Grid3<T>& grid) {
  const Extent3& e = grid.extent();
  STEREOBS_CHECK(e.nx > 0 && e.ny > 0 && e.nz > 0);
  const int dims[8] = {
      3, static_cast<int>(e.nx), static_cast<int>(e.ny), static_cast<int>(e.nz), 1, 1, 1, 1};
  nifti_set_debug_level(0);
  NiftiPtr nim(nifti_make_new_nim(dims, DatatypeOf<T>(), 1));
  if (!nim) throw Error("cannot create a NIfTI image for '" + path + "'");
  nim->nifti_type = NIFTI_FTYPE_NIFTI1_1;
  nim->xyz_units = NIFTI_UNITS_MM;
  nim->qform_code = NIFTI_XFORM_ALIGNED_ANAT;
  nim->quatern_b = nim->quatern_c = nim->quatern_d = 0.0f;
  nim->qfac = 1.0f;
  nim->qoffset_x = -0.5f * static_cast<float>(e.nx - 1);
  nim->qoffset_y = -0.5f * static_cast<float>(e.ny - 1);
  nim->qoffset_z = -0.5f * static_cast<float>(e.nz - 1);
  nim->qto_xyz =
      nifti_quatern_to_mat44(0, 0, 0, nim->qoffset_x, nim->qoffset_y, nim->qoffset_z, 1, 1, 1, 1);
  std::strncpy(nim->descrip, "stereobs volume", sizeof nim->descrip - 1);
  std::memcpy(nim->data, grid.data(), static_cast<size_t>(grid.size()) * sizeof(T));
  WriteAtomically(path, [&path, image = nim.get()](const std::string& temp) {
    if (nifti_set_filenames(image, temp.c_str(), 0, 1) != 0)
      throw Error("'" + path + "' is not a NIfTI file name (use .nii or .nii.gz)");
    // Write options 1 | 2: the data too, and leave the file open so that its close (where
    // gzip flushes) is checked here.
    znzFile file = nifti_image_write_hdr_img(image, 3, "wb");
    if (znz_isnull(file)) throw Error("error writing '" + path + "' (disk full?)");
    if (Xznzclose(&file) != 0) throw Error("error writing '" + path + "' (close failed)");
  });
}

template void WriteNifti(const std::string&, const Grid3<uint8_t>&);
template void WriteNifti(const std::string&, const Grid3<float>&);
template void WriteNifti(const std::string&, const Grid3<double>&);

std::array<double, 3> NiftiSpacing(const std::string& path) {
  nifti_set_debug_level(0);
  NiftiPtr nim(nifti_image_read(path.c_str(), 0));
  if (!nim) throw Error(path + ": not a readable NIfTI-1 file (bad or truncated header)");
  // niftilib reads a pixdim of 0 or NaN as 1: the header as written is checked, since such a
  // spacing is a damaged header, not 1 mm.
  int swapped = 0;
  std::unique_ptr<nifti_1_header, void (*)(void*)> raw(nifti_read_header(path.c_str(), &swapped, 0),
                                                       std::free);
  if (!raw) throw Error(path + ": not a readable NIfTI-1 file (bad or truncated header)");
  std::array<double, 3> spacing{1, 1, 1};
  for (int a = 0; a < 3 && a < nim->dim[0]; ++a) {
    const double d = std::fabs(static_cast<double>(raw->pixdim[a + 1]));
    if (!std::isfinite(d) || !(d > 0))
      throw Error(path + ": pixdim[" + std::to_string(a + 1) + "] is " +
                  std::to_string(raw->pixdim[a + 1]) +
                  "; the voxel spacing must be a positive number of mm");
    spacing[a] = d;
  }
  return spacing;
}

Grid3<double> ReadNifti(const std::string& path) {
  const uint64_t file_bytes = RequireRegularFile(path, "NIfTI file");
  nifti_set_debug_level(0);
  // The header first: its promises are checked before any voxel is allocated.
  NiftiPtr nim(nifti_image_read(path.c_str(), 0));
  if (!nim) throw Error(path + ": not a readable NIfTI-1 file (bad or truncated header)");
  const int ndim = nim->dim[0];
  if (ndim < 1 || ndim > 7)
    throw Error(path + ": the header's dimension count " + std::to_string(ndim) +
                " is not in 1..7");
  for (int d = 1; d <= ndim; ++d)
    if (nim->dim[d] < 1)
      throw Error(path + ": dimension " + std::to_string(d) + " is " + std::to_string(nim->dim[d]) +
                  "; every dimension needs at least one voxel");
  for (int d = 4; d <= ndim; ++d)
    if (nim->dim[d] > 1)
      throw Error(path + ": a 3D volume is needed, the file has " + std::to_string(ndim) +
                  " dimensions");
  const Extent3 e{nim->nx, ndim >= 2 ? nim->ny : 1, ndim >= 3 ? nim->nz : 1};
  uint64_t bytes = static_cast<uint64_t>(nim->nbyper > 0 ? nim->nbyper : 1);
  for (int64_t n : {e.nx, e.ny, e.nz})
    if (__builtin_mul_overflow(bytes, static_cast<uint64_t>(n), &bytes) ||
        bytes > (uint64_t{1} << 42))
      throw Error(path + ": " + std::to_string(e.nx) + " x " + std::to_string(e.ny) + " x " +
                  std::to_string(e.nz) + " voxels is too large");
  const bool compressed = nim->iname && nifti_is_gzfile(nim->iname);
  if (nim->iname_offset < 0)
    throw Error(path + ": negative vox_offset " + std::to_string(nim->iname_offset));
  const uint64_t offset = static_cast<uint64_t>(nim->iname_offset);
  if (!compressed) {
    uint64_t image_bytes = file_bytes;
    if (nim->iname && path != nim->iname)  // a .hdr/.img pair
      image_bytes = RequireRegularFile(nim->iname, "NIfTI image file");
    if (offset > image_bytes)
      throw Error(path + ": vox_offset " + std::to_string(offset) + " is past the end of the " +
                  std::to_string(image_bytes) + "-byte file");
    if (image_bytes - offset < bytes)
      throw Error(path + ": the header promises " + std::to_string(bytes) +
                  " bytes of voxel data, the file holds " + std::to_string(image_bytes - offset));
  }
  RequireMemory(bytes + static_cast<uint64_t>(e.Count()) * sizeof(double), "reading '" + path + "'",
                "use a smaller volume");
  // The voxels are read here, not by nifti_image_load, which would set NaN and infinite
  // floats to 0 without a word; the count read tells a truncated stream.
  znzFile file = znzopen(nim->iname, "rb", compressed ? 1 : 0);
  if (znz_isnull(file)) throw Error(path + ": cannot open its voxel data");
  nim->data = std::calloc(1, static_cast<size_t>(bytes));
  if (!nim->data) {
    znzclose(file);
    throw Error(path + ": out of memory for " + std::to_string(bytes) + " bytes of voxels");
  }
  size_t got = 0;
  // znzseek returns fseek's 0 or gzseek's new offset on success, -1 on failure.
  if (znzseek(file, static_cast<znz_off_t>(offset), SEEK_SET) >= 0)
    got = znzread(nim->data, 1, static_cast<size_t>(bytes), file);
  znzclose(file);
  if (got != bytes)
    throw Error(
        path + ": the header promises " + std::to_string(bytes) +
        " bytes of voxel data, but only " + std::to_string(got) + " could be read (" +
        (compressed ? "the compressed stream is truncated or corrupt" : "the file is short") + ")");
  if (nim->swapsize > 1 && nim->byteorder != nifti_short_order())
    nifti_swap_Nbytes(static_cast<size_t>(bytes) / static_cast<size_t>(nim->swapsize),
                      nim->swapsize, nim->data);
  Grid3<double> out(e);
  const size_t n = static_cast<size_t>(out.size());
  switch (nim->datatype) {
    case DT_UINT8:
      Convert<uint8_t>(nim->data, n, out.data());
      break;
    case DT_INT8:
      Convert<int8_t>(nim->data, n, out.data());
      break;
    case DT_INT16:
      Convert<int16_t>(nim->data, n, out.data());
      break;
    case DT_UINT16:
      Convert<uint16_t>(nim->data, n, out.data());
      break;
    case DT_INT32:
      Convert<int32_t>(nim->data, n, out.data());
      break;
    case DT_UINT32:
      Convert<uint32_t>(nim->data, n, out.data());
      break;
    case DT_FLOAT32:
      Convert<float>(nim->data, n, out.data());
      break;
    case DT_FLOAT64:
      Convert<double>(nim->data, n, out.data());
      break;
    default:
      throw Error(path + ": unsupported NIfTI datatype " + std::to_string(nim->datatype) +
                  " (supported: (u)int8, (u)int16, (u)int32, float32, float64)");
  }
  if (nim->scl_slope != 0.0f && !(nim->scl_slope == 1.0f && nim->scl_inter == 0.0f)) {
    for (size_t i = 0; i < n; ++i)
      out[static_cast<int64_t>(i)] = out[static_cast<int64_t>(i)] * nim->scl_slope + nim->scl_inter;
  }
  return out;
}

}  // namespace stereobs::io
