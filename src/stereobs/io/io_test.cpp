#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "stereobs/core/error.h"
#include "stereobs/io/nifti.h"
#include "stereobs/io/npy.h"
#include "stereobs/io/volume_file.h"

namespace stereobs::io {
namespace {

std::string TempPath(const std::string& name) {
  const auto dir = std::filesystem::path(STEREOBS_TEST_TMP) / "io";
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

template <typename T>
Grid3<T> Ramp(Extent3 e) {
  Grid3<T> g(e);
  for (int64_t n = 0; n < g.size(); ++n)
    g[n] = static_cast<T>((n * 37) % 251) + static_cast<T>(0.25 * (sizeof(T) > 1));
  return g;
}

template <typename T>
void ExpectSameValues(const Grid3<T>& original, const Grid3<double>& read) {
  ASSERT_EQ(read.extent(), original.extent());
  for (int64_t n = 0; n < original.size(); ++n)
    ASSERT_EQ(read[n], static_cast<double>(original[n])) << n;
}

TEST(Npy, round_trip_keeps_values_and_maps_shape_to_z_y_x) {
  const Grid3<uint8_t> g = Ramp<uint8_t>({5, 3, 2});
  const std::string path = TempPath("g.npy");
  WriteNpy(path, g);
  const NpyArray a = ReadNpy(path);
  EXPECT_EQ(a.dtype, "|u1");
  EXPECT_EQ(a.shape, (std::vector<int64_t>{2, 3, 5}));
  ExpectSameValues(g, ReadVolumeFile(path, VolumeFormat::kAuto));
  const Grid3<float> f = Ramp<float>({4, 4, 3});
  WriteNpy(TempPath("f.npy"), f);
  EXPECT_EQ(ReadNpy(TempPath("f.npy")).dtype, "<f4");
  ExpectSameValues(f, ReadVolumeFile(TempPath("f.npy"), VolumeFormat::kNpy));
}

TEST(Npy, header_is_padded_to_a_multiple_of_64_bytes) {
  WriteNpy(TempPath("h.npy"), Ramp<uint8_t>({7, 1, 1}));
  std::ifstream in(TempPath("h.npy"), std::ios::binary);
  char prefix[10];
  in.read(prefix, 10);
  EXPECT_EQ(std::string(prefix, 6), "\x93NUMPY");
  EXPECT_EQ(prefix[6], 1);
  const int header_len = static_cast<uint8_t>(prefix[8]) | (static_cast<uint8_t>(prefix[9]) << 8);
  EXPECT_EQ((10 + header_len) % 64, 0);
  std::string header(static_cast<size_t>(header_len), '\0');
  in.read(header.data(), header_len);
  EXPECT_EQ(header.back(), '\n');
  EXPECT_NE(header.find("'shape': (1, 1, 7)"), std::string::npos) << header;
}

TEST(Npy, one_dimensional_shape_has_a_trailing_comma) {
  WriteNpy(TempPath("v.npy"), std::vector<double>{1.5, 2.5, -3}, {3});
  const NpyArray a = ReadNpy(TempPath("v.npy"));
  EXPECT_EQ(a.shape, (std::vector<int64_t>{3}));
  EXPECT_EQ(a.ToDoubles(), (std::vector<double>{1.5, 2.5, -3}));
}

TEST(Npy, malformed_files_are_clear_errors) {
  std::ofstream(TempPath("bad.npy")) << "not numpy at all";
  EXPECT_THROW(ReadNpy(TempPath("bad.npy")), Error);
  EXPECT_THROW(ReadNpy(TempPath("missing.npy")), Error);
  // A valid header whose data is cut short.
  WriteNpy(TempPath("cut.npy"), Ramp<float>({8, 8, 8}));
  std::filesystem::resize_file(TempPath("cut.npy"), 200);
  try {
    ReadNpy(TempPath("cut.npy"));
    FAIL();
  } catch (const Error& e) {
    // 200 bytes less the 128-byte header: 72 of the 2048 bytes 8 x 8 x 8 floats need.
    EXPECT_NE(std::string(e.what()).find("has 72 bytes"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("need 2048"), std::string::npos) << e.what();
  }
}

TEST(Nifti, round_trip_plain_and_compressed) {
  for (const char* name : {"g.nii", "g.nii.gz"}) {
    const Grid3<uint8_t> g = Ramp<uint8_t>({6, 5, 4});
    WriteNifti(TempPath(name), g);
    ExpectSameValues(g, ReadVolumeFile(TempPath(name), VolumeFormat::kAuto));
    const Grid3<float> f = Ramp<float>({3, 4, 5});
    WriteNifti(TempPath(std::string("f") + name), f);
    ExpectSameValues(f, ReadNifti(TempPath(std::string("f") + name)));
  }
  // Compressed is smaller for this compressible ramp.
  EXPECT_LT(std::filesystem::file_size(TempPath("g.nii.gz")),
            std::filesystem::file_size(TempPath("g.nii")));
}

TEST(Nifti, header_is_nifti1_single_file_with_unit_spacing) {
  WriteNifti(TempPath("h.nii"), Ramp<uint8_t>({4, 4, 4}));
  std::ifstream in(TempPath("h.nii"), std::ios::binary);
  std::vector<char> header(352);
  in.read(header.data(), 352);
  int32_t sizeof_hdr;
  std::memcpy(&sizeof_hdr, header.data(), 4);
  EXPECT_EQ(sizeof_hdr, 348);
  EXPECT_EQ(std::string(header.data() + 344, 3), "n+1");
  int16_t dim[8];
  std::memcpy(dim, header.data() + 40, sizeof dim);
  EXPECT_EQ(dim[0], 3);
  EXPECT_EQ(dim[1], 4);
  float pixdim[8];
  std::memcpy(pixdim, header.data() + 76, sizeof pixdim);
  EXPECT_EQ(pixdim[1], 1.0f);
  EXPECT_EQ(pixdim[3], 1.0f);
}

TEST(Nifti, unreadable_files_are_clear_errors) {
  std::ofstream(TempPath("bad.nii")) << "garbage";
  EXPECT_THROW(ReadNifti(TempPath("bad.nii")), Error);
  EXPECT_THROW(ReadNifti(TempPath("none.nii")), Error);
  EXPECT_THROW(WriteNifti(TempPath("x.txt"), Ramp<uint8_t>({2, 2, 2})), Error);
}

TEST(Raw, reads_little_endian_voxels_of_the_given_shape_and_type) {
  const std::vector<uint16_t> values = {1, 2, 300, 65535, 7, 8};
  std::ofstream(TempPath("v.raw"), std::ios::binary)
      .write(reinterpret_cast<const char*>(values.data()), 12);
  const Grid3<double> g =
      ReadVolumeFile(TempPath("v.raw"), VolumeFormat::kAuto, {{3, 2, 1}, "uint16"});
  EXPECT_EQ(g.extent(), (Extent3{3, 2, 1}));
  EXPECT_EQ(g(0, 1, 0), 65535.0);
  EXPECT_EQ(g(2, 0, 0), 300.0);
}

TEST(Raw, size_mismatch_and_missing_shape_are_errors) {
  std::ofstream(TempPath("w.raw"), std::ios::binary).write("abcdefgh", 8);
  try {
    ReadRaw(TempPath("w.raw"), {{3, 3, 1}, "uint8"});
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("has 8 bytes, but a uint8 volume of 3 x 3 x 1 needs 9"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(ReadRaw(TempPath("w.raw"), {{0, 0, 0}, "uint8"}), Error);
  EXPECT_THROW(FormatFromPath("volume.tiff"), Error);
}

}  // namespace
}  // namespace stereobs::io
