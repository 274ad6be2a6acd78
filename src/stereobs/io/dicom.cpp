#include "stereobs/io/dicom.h"

#include <fcntl.h>
#include <gdcmImageReader.h>
#include <gdcmStringFilter.h>
#include <gdcmTrace.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "stereobs/core/bytes.h"
#include "stereobs/core/error.h"
#include "stereobs/core/files.h"
#include "stereobs/core/grid.h"
#include "stereobs/core/memory.h"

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

// A DICOM Part 10 file's preamble, magic and file meta information (group 0002, explicit VR
// little endian), walked element by element: each must fit in the file. GDCM asserts, and so
// aborts the process, on a file cut short inside its meta information; this is checked first.
void CheckFileMeta(const std::string& path) {
  const std::string head = ReadRegularFile(path, "DICOM file", uint64_t{1} << 31);
  auto fail = [&](const std::string& why) { return Error(path + ": " + why); };
  if (head.size() < 132 || head.compare(128, 4, "DICM") != 0)
    throw fail("not a DICOM file (no DICM magic after the 128-byte preamble)");
  size_t at = 132;
  bool any = false;
  while (at + 8 <= head.size()) {
    uint16_t group = 0;
    std::memcpy(&group, head.data() + at, 2);
    if (group != 0x0002) break;
    const std::string vr = head.substr(at + 4, 2);
    uint64_t length = 0, header = 8;
    if (vr == "OB" || vr == "OW" || vr == "OF" || vr == "SQ" || vr == "UT" || vr == "UN") {
      if (at + 12 > head.size()) throw fail("its file meta information is cut short");
      uint32_t l = 0;
      std::memcpy(&l, head.data() + at + 8, 4);
      length = l;
      header = 12;
    } else {
      uint16_t l = 0;
      std::memcpy(&l, head.data() + at + 6, 2);
      length = l;
    }
    if (at + header + length > head.size())
      throw fail("its file meta information is cut short (an element runs past the end)");
    at += header + length;
    any = true;
  }
  if (!any || at + 8 > head.size()) throw fail("cut short after its file meta information");
  // The pixel data element (7FE0,0010) of native (uncompressed) data: its value must be in the
  // file. GDCM only warns of a short one, and hands back zeros for what is missing.
  static constexpr char kPixelData[4] = {'\xe0', '\x7f', '\x10', '\x00'};
  for (size_t tag = head.find(std::string_view(kPixelData, 4), at); tag != std::string::npos;
       tag = head.find(std::string_view(kPixelData, 4), tag + 1)) {
    if (tag + 8 > head.size()) break;
    uint64_t length = 0, value = 0;
    const std::string vr = head.substr(tag + 4, 2);
    if ((vr == "OW" || vr == "OB") && tag + 12 <= head.size() && head[tag + 6] == 0 &&
        head[tag + 7] == 0) {
      uint32_t l = 0;
      std::memcpy(&l, head.data() + tag + 8, 4);
      length = l;
      value = tag + 12;
    } else {
      uint32_t l = 0;  // implicit VR: the length follows the tag
      std::memcpy(&l, head.data() + tag + 4, 4);
      length = l;
      value = tag + 8;
    }
    if (length == 0xffffffffu) break;  // encapsulated (compressed): its codec checks it
    if (value + length > head.size())
      throw fail("its pixel data is incomplete: " + std::to_string(head.size() - value) +
                 " bytes of the " + std::to_string(length) +
                 " it declares (the file is cut short)");
    break;
  }
}

// Text from a file as a message may show it: bytes outside printable ASCII become '?'.
std::string Printable(std::string text) {
  for (char& c : text)
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) > 0x7e) c = '?';
  return text;
}

// A number of the dataset given as text (DS), or nothing when absent; an Error when it is
// given but not a finite number.
std::optional<std::vector<double>> Numbers(const std::string& path, const gdcm::StringFilter& f,
                                           const gdcm::Tag& tag, const char* name) {
  const std::string text = f.ToString(tag);
  if (text.find_first_not_of(" \0") == std::string::npos) return std::nullopt;
  std::vector<double> out;
  size_t start = 0;
  while (start <= text.size()) {
    const size_t end = std::min(text.find('\\', start), text.size());
    const std::string part = text.substr(start, end - start);
    char* stop = nullptr;
    const double v = std::strtod(part.c_str(), &stop);
    if (stop == part.c_str() || !std::isfinite(v))
      throw Error(path + ": " + name + " is '" + Printable(text) + "', not a finite number");
    out.push_back(v);
    start = end + 1;
  }
  return out;
}

Slice ReadSlice(const std::string& path, size_t files) {
  CheckFileMeta(path);
  gdcm::ImageReader reader;
  reader.SetFileName(path.c_str());
  if (!reader.Read()) throw Error(path + ": not a readable DICOM image");
  const gdcm::Image& image = reader.GetImage();
  Slice s;
  s.file = path;
  gdcm::StringFilter strings;
  strings.SetFile(reader.GetFile());
  s.series = Printable(strings.ToString(gdcm::Tag(0x0020, 0x000e)));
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
  // GDCM reads a spacing, slope or intercept it cannot parse as 1 (or 0): check the text.
  if (const auto spacing = Numbers(path, strings, gdcm::Tag(0x0028, 0x0030), "PixelSpacing")) {
    if (spacing->size() != 2 || !((*spacing)[0] > 0) || !((*spacing)[1] > 0))
      throw Error(path + ": PixelSpacing must be two positive numbers of mm, not '" +
                  Printable(strings.ToString(gdcm::Tag(0x0028, 0x0030))) + "'");
  }
  const auto slope_text = Numbers(path, strings, gdcm::Tag(0x0028, 0x1053), "RescaleSlope");
  if (slope_text && (slope_text->size() != 1 || (*slope_text)[0] == 0))
    throw Error(path + ": RescaleSlope must be one non-zero number");
  Numbers(path, strings, gdcm::Tag(0x0028, 0x1052), "RescaleIntercept");
  // The memory for the whole series, from what this header claims, before any pixel buffer.
  const uint64_t pixels = uint64_t{s.columns} * s.rows;
  RequireMemory(pixels * (static_cast<uint64_t>(format.GetPixelSize()) + 16) * files,
                "the DICOM series of '" + path + "' (" + std::to_string(s.columns) + " x " +
                    std::to_string(s.rows) + " pixels, " + std::to_string(files) + " files)",
                "give a smaller series");
  std::vector<char> buffer(image.GetBufferLength());
  // A file cut short in its pixel data: GDCM only warns, and would hand back zeros.
  const gdcm::DataElement& data =
      reader.GetFile().GetDataSet().GetDataElement(gdcm::Tag(0x7fe0, 0x0010));
  if (const gdcm::ByteValue* bytes = data.GetByteValue();
      !data.IsEmpty() && bytes && bytes->GetLength() < buffer.size())
    throw Error(path + ": its pixel data is incomplete (" + std::to_string(bytes->GetLength()) +
                " bytes of the " + std::to_string(buffer.size()) + " its header promises)");
  if (data.IsEmpty()) throw Error(path + ": it holds no pixel data");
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

// Reads exactly `n` bytes from `fd` into `out`: false when the stream ends first.
bool ReadExactly(int fd, char* out, size_t n) {
  for (size_t at = 0; at < n;) {
    const ssize_t got = ::read(fd, out + at, n - at);
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) return false;
    at += static_cast<size_t>(got);
  }
  return true;
}

// A series' slices, each read by ReadSlice, in one child process. GDCM asserts, and so aborts
// the process, on some damaged files (a dataset cut short in places); a child that dies takes
// only its reads with it. The child runs GDCM alone (no thread pool) and hands each slice, or
// the first Error, back through a pipe as one length-prefixed record, so that the parent knows
// which file it was reading when it died. One child for the series, not one per slice: a fork
// costs milliseconds, far more than a small slice's read.
std::vector<Slice> ReadSeriesIsolated(const std::vector<std::string>& files) {
  const std::string& first = files.front();
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0)
    throw Error(first + ": cannot start its reader: " + std::strerror(errno));
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    throw Error(first + ": cannot start its reader: " + std::strerror(errno));
  }
  if (pid == 0) {
    ::close(fds[0]);
    // The library's own messages (an assertion's text) are not the user's: the parent says
    // what happened.
    if (const int null = ::open("/dev/null", O_WRONLY | O_CLOEXEC); null >= 0) ::dup2(null, 2);
    gdcm::Trace::DebugOff();
    gdcm::Trace::WarningOff();
    gdcm::Trace::ErrorOff();
    for (const std::string& path : files) {
      ByteWriter w;
      bool failed = false;
      try {
        const Slice s = ReadSlice(path, files.size());
        w.Put<uint8_t>(1);
        w.PutString(s.series);
        w.Put<uint32_t>(s.columns);
        w.Put<uint32_t>(s.rows);
        w.PutArray(s.orientation.data(), 6);
        w.PutArray(s.position.data(), 3);
        w.PutArray(s.pixel_spacing.data(), 2);
        w.PutArray(s.values.data(), s.values.size());
      } catch (const std::exception& e) {
        w = ByteWriter();
        w.Put<uint8_t>(0);
        w.PutString(e.what());
        failed = true;
      }
      const uint64_t length = w.bytes().size();
      std::string record(reinterpret_cast<const char*>(&length), sizeof length);
      record += w.bytes();
      for (size_t at = 0; at < record.size();) {
        const ssize_t n = ::write(fds[1], record.data() + at, record.size() - at);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) ::_exit(3);
        at += static_cast<size_t>(n);
      }
      if (failed) break;
    }
    ::_exit(0);
  }
  ::close(fds[1]);
  // The records as they come, one slice in memory beyond those already read. The child is
  // waited for whatever happens here: closing the pipe ends one that is still writing.
  std::vector<Slice> slices;
  std::optional<std::string> error;
  const auto end_child = [&] {
    ::close(fds[0]);
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    return status;
  };
  int status = 0;
  try {
    std::string payload;
    while (slices.size() < files.size()) {
      uint64_t length = 0;
      if (!ReadExactly(fds[0], reinterpret_cast<char*>(&length), sizeof length)) break;
      if (length == 0 || length > (uint64_t{1} << 40)) break;
      payload.resize(length);
      if (!ReadExactly(fds[0], payload.data(), payload.size())) break;
      const std::string& path = files[slices.size()];
      ByteReader r(payload, path + " (as read)");
      if (r.Get<uint8_t>() == 0) {
        error = r.GetString();
        break;
      }
      Slice& s = slices.emplace_back();
      s.file = path;
      s.series = r.GetString();
      s.columns = r.Get<uint32_t>();
      s.rows = r.Get<uint32_t>();
      const std::vector<double> orientation = r.GetArray<double>(), position = r.GetArray<double>(),
                                spacing = r.GetArray<double>();
      if (orientation.size() != 6 || position.size() != 3 || spacing.size() != 2)
        r.Fail("a slice's geometry of the wrong size");
      std::copy(orientation.begin(), orientation.end(), s.orientation.begin());
      std::copy(position.begin(), position.end(), s.position.begin());
      std::copy(spacing.begin(), spacing.end(), s.pixel_spacing.begin());
      s.values = r.GetArray<double>();
      r.ExpectEnd();
    }
  } catch (...) {
    end_child();
    throw;
  }
  status = end_child();
  if (error) throw Error(*error);
  if (slices.size() < files.size())
    throw Error(files[slices.size()] + ": the DICOM reader stopped on it (" +
                (WIFSIGNALED(status) ? std::string(strsignal(WTERMSIG(status)))
                                     : "status " + std::to_string(WEXITSTATUS(status))) +
                "): the file is damaged or cut short");
  return slices;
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
  std::vector<Slice> slices = ReadSeriesIsolated(files);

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
