// A generated corpus of bad volume files: each must be a clear Error that names the file and
// the defect, before any large allocation, never a crash or a silent read.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

#include "stereobs/core/error.h"
#include "stereobs/io/nifti.h"
#include "stereobs/io/npy.h"
#include "stereobs/io/volume_file.h"

namespace stereobs::io {
namespace {

namespace fs = std::filesystem;

std::string Path(const std::string& name) {
  const fs::path dir = fs::path(STEREOBS_TEST_TMP) / "bad_volumes";
  fs::create_directories(dir);
  return (dir / name).string();
}

void WriteBytes(const std::string& path, const std::string& bytes) {
  fs::remove(path);
  std::ofstream(path, std::ios::binary)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

// An NPY file with this header dictionary (version 1) and `data` bytes after it.
std::string NpyFile(const std::string& dict, size_t data) {
  std::string header = dict;
  header.append((64 - (10 + header.size() + 1) % 64) % 64, ' ');
  header += '\n';
  std::string out("\x93NUMPY\x01\x00", 8);
  out += static_cast<char>(header.size() & 0xff);
  out += static_cast<char>(header.size() >> 8);
  return out + header + std::string(data, '\0');
}

// The Error message of reading `path`; fails the test when there is none.
std::string ReadError(const std::string& path, VolumeFormat format = VolumeFormat::kAuto,
                      const RawLayout& raw = {}) {
  try {
    ReadVolumeFile(path, format, raw);
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos)
        << "the message does not name the file: " << e.what();
    return e.what();
  }
  ADD_FAILURE() << path << " was read without an error";
  return "";
}

#define EXPECT_ERROR_HAS(message, part) \
  EXPECT_NE((message).find(part), std::string::npos) << "message: " << (message)

TEST(BadVolumes, npy_headers_that_lie_are_errors_before_allocation) {
  const std::string dict = "{'descr': '|u1', 'fortran_order': False, 'shape': ";
  struct Case {
    const char* name;
    std::string bytes;
    const char* expected;
  };
  const std::string huge_len = std::string("\x93NUMPY\x02\x00\xf0\xff\xff\xff", 12) + "{'descr'";
  const Case cases[] = {
      {"huge_header.npy", huge_len, "header length 4294967280 is impossible"},
      {"overflow.npy", NpyFile(dict + "(4294967296, 4294967296, 4294967296), }", 0),
       "too large to address"},
      {"negative.npy", NpyFile(dict + "(4, -4, 4), }", 0), "negative NPY dimension"},
      {"zero.npy", NpyFile(dict + "(0, 4, 4), }", 0), "has no voxels"},
      {"short.npy", NpyFile(dict + "(4, 4, 4), }", 63), "has 63 bytes, but its shape (4, 4, 4)"},
      {"long.npy", NpyFile(dict + "(4, 4, 4), }", 65), "has 65 bytes"},
      {"absurd.npy", NpyFile(dict + "(100000, 100000, 100000), }", 16), "need 1000000000000000"},
      {"no_shape.npy", NpyFile("{'descr': '|u1', 'fortran_order': False, }", 8), "no 'shape'"},
      {"bad_shape.npy", NpyFile(dict + "(4, x, 4), }", 64), "bad NPY shape"},
      {"no_descr.npy", NpyFile("{'shape': (4, 4, 4), }", 64), "no 'descr'"},
      {"big_endian.npy",
       NpyFile("{'descr': '>f8', 'fortran_order': False, 'shape': (2, 2, 2), }", 64),
       "unsupported NPY dtype"},
      {"two_d.npy", NpyFile(dict + "(8, 8), }", 64), "3D array is needed"},
      {"not_npy.npy", "plain text, no magic", "not an NPY file"},
      {"magic_only.npy", "\x93NUMPY\x01", "not an NPY file"},
  };
  for (const Case& c : cases) {
    WriteBytes(Path(c.name), c.bytes);
    EXPECT_ERROR_HAS(ReadError(Path(c.name)), c.expected);
  }
}

TEST(BadVolumes, nan_and_infinite_voxels_name_the_first_bad_voxel) {
  Grid3<float> g(Extent3{3, 2, 2});
  for (int64_t n = 0; n < g.size(); ++n) g[n] = 1.0f;
  g(2, 1, 0) = std::numeric_limits<float>::quiet_NaN();
  WriteNpy(Path("nan.npy"), g);
  EXPECT_ERROR_HAS(ReadError(Path("nan.npy")), "voxel (2, 1, 0) is NaN");
  WriteNifti(Path("nan.nii.gz"), g);
  EXPECT_ERROR_HAS(ReadError(Path("nan.nii.gz")), "voxel (2, 1, 0) is NaN");
  g(2, 1, 0) = 1.0f;
  g(0, 0, 1) = -std::numeric_limits<float>::infinity();
  WriteNpy(Path("inf.npy"), g);
  EXPECT_ERROR_HAS(ReadError(Path("inf.npy")), "voxel (0, 0, 1) is infinite");
}

TEST(BadVolumes, nifti_files_that_promise_more_than_they_hold_are_errors) {
  Grid3<uint8_t> g(Extent3{16, 16, 16});
  for (int64_t n = 0; n < g.size(); ++n) g[n] = static_cast<uint8_t>(n * 7);
  WriteNifti(Path("good.nii"), g);
  WriteNifti(Path("good.nii.gz"), g);
  const std::string nii = ReadBytes(Path("good.nii")), gz = ReadBytes(Path("good.nii.gz"));

  WriteBytes(Path("cut.nii"), nii.substr(0, nii.size() - 100));
  EXPECT_ERROR_HAS(ReadError(Path("cut.nii")), "promises 4096 bytes of voxel data");
  WriteBytes(Path("cut.nii.gz"), gz.substr(0, gz.size() / 2));
  EXPECT_ERROR_HAS(ReadError(Path("cut.nii.gz")), "truncated or corrupt");
  WriteBytes(Path("header_only.nii"), nii.substr(0, 200));
  EXPECT_ERROR_HAS(ReadError(Path("header_only.nii")), "not a readable NIfTI-1 file");

  // vox_offset (a float at byte 108) far past the end of the file.
  std::string far = nii;
  const float offset = 1e6f;
  std::memcpy(far.data() + 108, &offset, 4);
  WriteBytes(Path("far.nii"), far);
  ReadError(Path("far.nii"));

  // A negative and a zero dimension (int16 dim[1] at byte 42, dim[0] at byte 40).
  std::string negative = nii;
  const int16_t minus = -5, zero = 0;
  std::memcpy(negative.data() + 42, &minus, 2);
  WriteBytes(Path("negative.nii"), negative);
  ReadError(Path("negative.nii"));
  std::string no_dims = nii;
  std::memcpy(no_dims.data() + 40, &zero, 2);
  WriteBytes(Path("no_dims.nii"), no_dims);
  ReadError(Path("no_dims.nii"));

  // Huge dimensions in a small file.
  std::string huge = nii;
  const int16_t big = 32000;
  for (int d = 1; d <= 3; ++d) std::memcpy(huge.data() + 40 + 2 * d, &big, 2);
  WriteBytes(Path("huge.nii"), huge);
  ReadError(Path("huge.nii"));

  WriteBytes(Path("garbage.nii.gz"), "definitely not gzip");
  ReadError(Path("garbage.nii.gz"));
}

TEST(BadVolumes, raw_volumes_check_their_size_without_overflow) {
  WriteBytes(Path("v.raw"), std::string(64, '\0'));
  RawLayout raw;
  raw.shape = {int64_t{1} << 40, int64_t{1} << 40, int64_t{1} << 40};
  EXPECT_ERROR_HAS(ReadError(Path("v.raw"), VolumeFormat::kRaw, raw), "too large");
  raw.shape = {4, 4, 5};
  EXPECT_ERROR_HAS(ReadError(Path("v.raw"), VolumeFormat::kRaw, raw), "has 64 bytes");
  raw.shape = {4, 4, 4};
  EXPECT_EQ(ReadVolumeFile(Path("v.raw"), VolumeFormat::kRaw, raw).size(), 64);
}

TEST(BadVolumes, paths_that_are_not_regular_files_name_the_reason) {
  fs::create_directories(Path("a_directory.nii"));
  EXPECT_ERROR_HAS(ReadError(Path("a_directory.nii")), "is a directory");
  fs::remove(Path("fifo.npy"));
  ASSERT_EQ(::mkfifo(Path("fifo.npy").c_str(), 0600), 0);
  EXPECT_ERROR_HAS(ReadError(Path("fifo.npy")), "FIFO");
  fs::remove(Path("loop_a.nii"));
  fs::remove(Path("loop_b.nii"));
  fs::create_symlink(Path("loop_b.nii"), Path("loop_a.nii"));
  fs::create_symlink(Path("loop_a.nii"), Path("loop_b.nii"));
  EXPECT_ERROR_HAS(ReadError(Path("loop_a.nii")), "loop of symbolic links");
  EXPECT_ERROR_HAS(ReadError(Path("missing.nii")), "no such file");
}

TEST(BadVolumes, an_unreadable_file_names_the_reason) {
  WriteBytes(Path("locked.npy"),
             NpyFile("{'descr': '|u1', 'fortran_order': False, 'shape': (1, 1, 1), }", 1));
  fs::permissions(Path("locked.npy"), fs::perms::none);
  if (::geteuid() == 0) {
    GTEST_SKIP() << "running as root, which reads any file: the unreadable case is not testable";
  }
  EXPECT_ERROR_HAS(ReadError(Path("locked.npy")), "cannot be read");
}

}  // namespace
}  // namespace stereobs::io
