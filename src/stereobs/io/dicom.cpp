#include "stereobs/io/dicom.h"

#include <gdcmImageReader.h>
#include <gdcmStringFilter.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <vector>

#include "stereobs/core/error.h"
#include "stereobs/core/grid.h"

namespace stereobs::io {
namespace {

namespace fs = std::filesystem;

struct Slice {
  std::string file;
  std::string series;
  unsigned columns = 0, rows = 0;
  std::array<double, 6> orientation{};
  std::array<double, 3> position{};
  std::array<double, 2> pixel_spacing{};
  double along = 0;            // position along the normal
  std::vector<double> values;  // rows x columns, row 0 at the top
};

template <typename T>
void Rescale(const std::vector<char>& buffer, double slope, double intercept,
             std::vector<double>& out) {
  const size_t n = buffer.size() / sizeof(T);
  out.resize(n);
  for (size_t i = 0; i < n; ++i) {
    T v;
    std::memcpy(&v, buffer.data() + i * sizeof(T), sizeof(T));
    out[i] = slope * static_cast<double>(v) + intercept;
  }
}

Slice ReadSlice(const std::string& path) {
  gdcm::ImageReader reader;
  reader.SetFileName(path.c_str());
  if (!reader.Read()) throw Error(path + ": not a readable DICOM image");
  const gdcm::Image& image = reader.GetImage();
  Slice s;
  s.file = path;
  gdcm::StringFilter strings;
  strings.SetFile(reader.GetFile());
  s.series = strings.ToString(gdcm::Tag(0x0020, 0x000e));
  if (image.GetNumberOfDimensions() == 3 && image.GetDimensions()[2] > 1)
    throw Error(path + ": a multi-frame image; a series here is one single-frame file per slice");
  s.columns = image.GetDimensions()[0];
  s.rows = image.GetDimensions()[1];
  const gdcm::PixelFormat format = image.GetPixelFormat();
  if (format.GetSamplesPerPixel() != 1)
    throw Error(path + ": " + std::to_string(format.GetSamplesPerPixel()) +
                " samples per pixel; a volume needs grayscale images");
  for (int a = 0; a < 6; ++a) s.orientation[a] = image.GetDirectionCosines()[a];
  for (int a = 0; a < 3; ++a) s.position[a] = image.GetOrigin()[a];
  s.pixel_spacing = {image.GetSpacing()[0], image.GetSpacing()[1]};
  std::vector<char> buffer(image.GetBufferLength());
  if (!image.GetBuffer(buffer.data())) throw Error(path + ": its pixel data cannot be decoded");
  const double slope = image.GetSlope(), intercept = image.GetIntercept();
  switch (format.GetScalarType()) {
    case gdcm::PixelFormat::UINT8:
      Rescale<uint8_t>(buffer, slope, intercept, s.values);
      break;
    case gdcm::PixelFormat::INT8:
      Rescale<int8_t>(buffer, slope, intercept, s.values);
      break;
    case gdcm::PixelFormat::UINT16:
      Rescale<uint16_t>(buffer, slope, intercept, s.values);
      break;
    case gdcm::PixelFormat::INT16:
      Rescale<int16_t>(buffer, slope, intercept, s.values);
      break;
    case gdcm::PixelFormat::UINT32:
      Rescale<uint32_t>(buffer, slope, intercept, s.values);
      break;
    case gdcm::PixelFormat::INT32:
      Rescale<int32_t>(buffer, slope, intercept, s.values);
      break;
    case gdcm::PixelFormat::FLOAT32:
      Rescale<float>(buffer, slope, intercept, s.values);
      break;
    case gdcm::PixelFormat::FLOAT64:
      Rescale<double>(buffer, slope, intercept, s.values);
      break;
    default:
      throw Error(path + ": unsupported pixel type " + format.GetScalarTypeAsString());
  }
  if (s.values.size() != static_cast<size_t>(s.columns) * s.rows)
    throw Error(path + ": " + std::to_string(s.values.size()) + " pixels where " +
                std::to_string(s.columns) + " x " + std::to_string(s.rows) + " are promised");
  for (double v : s.values) {
    if (!std::isfinite(v)) throw Error(path + ": a pixel is NaN or infinite");
    if (std::fabs(v) > kMaxGrayLevel)
      throw Error(path + ": a pixel is beyond the 1e15 in magnitude that a render keeps finite");
  }
  return s;
}

std::string Mm(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.4g mm", v);
  return text;
}

}  // namespace

SpacedVolume ReadDicomSeries(const std::string& directory) {
  std::error_code ec;
  if (!fs::is_directory(directory, ec)) throw Error(directory + ": not a directory");
  std::vector<std::string> files;
  for (const auto& entry : fs::directory_iterator(directory, ec))
    if (entry.is_regular_file(ec)) files.push_back(entry.path().string());
  if (ec) throw Error(directory + ": cannot be listed: " + ec.message());
  std::sort(files.begin(), files.end());
  if (files.empty()) throw Error(directory + ": holds no DICOM files");
  std::vector<Slice> slices;
  for (const std::string& f : files) slices.push_back(ReadSlice(f));

  const Slice& first = slices.front();
  for (const Slice& s : slices) {
    if (s.series != first.series)
      throw Error(s.file + ": belongs to series " + s.series + ", " + first.file + " to " +
                  first.series + "; a series directory holds one series");
    if (s.columns != first.columns || s.rows != first.rows)
      throw Error(s.file + ": " + std::to_string(s.columns) + " x " + std::to_string(s.rows) +
                  " pixels, the series' first slice " + std::to_string(first.columns) + " x " +
                  std::to_string(first.rows));
    for (int a = 0; a < 6; ++a)
      if (std::fabs(s.orientation[a] - first.orientation[a]) > 1e-4)
        throw Error(s.file + ": its orientation (ImageOrientationPatient) differs from " +
                    first.file + "'s");
    for (int a = 0; a < 2; ++a)
      if (std::fabs(s.pixel_spacing[a] - first.pixel_spacing[a]) > 1e-4 * first.pixel_spacing[a])
        throw Error(s.file + ": pixel spacing " + Mm(s.pixel_spacing[a]) + " differs from " +
                    first.file + "'s " + Mm(first.pixel_spacing[a]));
  }
  const auto& o = first.orientation;
  const std::array<double, 3> normal{o[1] * o[5] - o[2] * o[4], o[2] * o[3] - o[0] * o[5],
                                     o[0] * o[4] - o[1] * o[3]};
  for (Slice& s : slices)
    s.along = s.position[0] * normal[0] + s.position[1] * normal[1] + s.position[2] * normal[2];
  std::sort(slices.begin(), slices.end(),
            [](const Slice& a, const Slice& b) { return a.along < b.along; });

  double step = 1;
  if (slices.size() > 1) {
    std::vector<double> gaps;
    for (size_t n = 1; n < slices.size(); ++n) {
      const double gap = slices[n].along - slices[n - 1].along;
      if (gap < 1e-6)
        throw Error(slices[n].file + ": at the same position as " + slices[n - 1].file);
      gaps.push_back(gap);
    }
    std::vector<double> sorted = gaps;
    std::sort(sorted.begin(), sorted.end());
    step = sorted[sorted.size() / 2];  // the median: a missing or moved slice stands out
    for (size_t n = 0; n < gaps.size(); ++n) {
      if (std::fabs(gaps[n] - step) <= 0.01 * step) continue;
      const double missing = gaps[n] / step - 1;
      if (std::fabs(missing - std::round(missing)) < 0.01)
        throw Error(slices[n + 1].file + ": " + std::to_string(std::lround(missing)) +
                    " slice(s) missing before it (" + Mm(gaps[n]) + " from " + slices[n].file +
                    ", the series' spacing is " + Mm(step) + ")");
      throw Error(slices[n + 1].file + ": " + Mm(gaps[n]) + " from " + slices[n].file +
                  " where the series' slices are " + Mm(step) +
                  " apart; the slices must be equally spaced");
    }
  }

  SpacedVolume v;
  const Extent3 e{first.columns, first.rows, static_cast<int64_t>(slices.size())};
  v.voxels = Grid3<double>(e);
  v.spacing = {first.pixel_spacing[0], first.pixel_spacing[1], step};
  for (int64_t k = 0; k < e.nz; ++k) {
    const Slice& s = slices[static_cast<size_t>(k)];
    for (int64_t row = 0; row < e.ny; ++row)
      std::copy(s.values.begin() + row * e.nx, s.values.begin() + (row + 1) * e.nx,
                &v.voxels(0, e.ny - 1 - row, k));
  }
  return v;
}

}  // namespace stereobs::io
