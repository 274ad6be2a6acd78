#include "stereobs/io/nifti.h"

#include <nifti1_io.h>

#include <cstring>
#include <filesystem>
#include <memory>

#include "stereobs/core/check.h"
#include "stereobs/core/error.h"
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
  WriteAtomically(path, [&](const std::string& temp) {
    if (nifti_set_filenames(nim.get(), temp.c_str(), 0, 1) != 0)
      throw Error("'" + path + "' is not a NIfTI file name (use .nii or .nii.gz)");
    // Write options 1 | 2: the data too, and leave the file open so that its close (where
    // gzip flushes) is checked here.
    znzFile file = nifti_image_write_hdr_img(nim.get(), 3, "wb");
    if (znz_isnull(file)) throw Error("error writing '" + path + "' (disk full?)");
    if (Xznzclose(&file) != 0) throw Error("error writing '" + path + "' (close failed)");
  });
}

template void WriteNifti(const std::string&, const Grid3<uint8_t>&);
template void WriteNifti(const std::string&, const Grid3<float>&);
template void WriteNifti(const std::string&, const Grid3<double>&);

Grid3<double> ReadNifti(const std::string& path) {
  if (!std::filesystem::exists(path)) throw Error("cannot open '" + path + "': no such file");
  nifti_set_debug_level(0);
  NiftiPtr nim(nifti_image_read(path.c_str(), 1));
  if (!nim || !nim->data) throw Error(path + ": not a readable NIfTI-1 file");
  const int ndim = nim->dim[0];
  for (int d = 4; d <= ndim; ++d)
    if (nim->dim[d] > 1)
      throw Error(path + ": a 3D volume is needed, the file has " + std::to_string(ndim) +
                  " dimensions");
  Extent3 e{nim->nx, ndim >= 2 ? nim->ny : 1, ndim >= 3 ? nim->nz : 1};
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
