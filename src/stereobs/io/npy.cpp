#include "stereobs/io/npy.h"

#include <cstring>
#include <fstream>
#include <optional>
#include <sstream>

#include "stereobs/core/check.h"
#include "stereobs/core/error.h"
#include "stereobs/core/files.h"
#include "stereobs/io/atomic_file.h"

namespace stereobs::io {
namespace {

int ElementSize(const std::string& dtype, const std::string& path) {
  if (dtype == "|u1" || dtype == "<u1" || dtype == "|i1") return 1;
  if (dtype == "<i2" || dtype == "<u2") return 2;
  if (dtype == "<i4" || dtype == "<u4" || dtype == "<f4") return 4;
  if (dtype == "<f8" || dtype == "<i8" || dtype == "<u8") return 8;
  throw Error(path + ": unsupported NPY dtype '" + dtype +
              "' (supported: little-endian uint8, int8, (u)int16, (u)int32, (u)int64, float32, "
              "float64)");
}

template <typename T>
void AppendAs(const uint8_t* bytes, int64_t count, std::vector<double>& out) {
  for (int64_t n = 0; n < count; ++n) {
    T v;
    std::memcpy(&v, bytes + n * static_cast<int64_t>(sizeof(T)), sizeof(T));
    out.push_back(static_cast<double>(v));
  }
}

// The text after "'key':" in an NPY header dictionary, spaces skipped; npos when absent.
size_t ValueOf(const std::string& header, const std::string& key) {
  size_t at = header.find("'" + key + "'");
  if (at == std::string::npos) return at;
  at = header.find_first_not_of(" ", at + key.size() + 2);
  if (at == std::string::npos || header[at] != ':') return std::string::npos;
  return header.find_first_not_of(" ", at + 1);
}

// The text from `open` at `at` to the next `close`, without them.
std::optional<std::string> Delimited(const std::string& header, size_t at, char open, char close) {
  if (at == std::string::npos || at >= header.size() || header[at] != open) return std::nullopt;
  const size_t end = header.find(close, at + 1);
  if (end == std::string::npos) return std::nullopt;
  return header.substr(at + 1, end - at - 1);
}

}  // namespace

template <>
std::string NpyDtype<uint8_t>() {
  return "|u1";
}
template <>
std::string NpyDtype<float>() {
  return "<f4";
}
template <>
std::string NpyDtype<double>() {
  return "<f8";
}

int64_t NpyArray::Count() const {
  int64_t n = 1;
  for (int64_t s : shape) n *= s;
  return n;
}

std::vector<double> NpyArray::ToDoubles() const {
  std::vector<double> out;
  out.reserve(static_cast<size_t>(Count()));
  const uint8_t* b = bytes.data();
  const int64_t n = Count();
  if (dtype == "|u1" || dtype == "<u1")
    AppendAs<uint8_t>(b, n, out);
  else if (dtype == "|i1")
    AppendAs<int8_t>(b, n, out);
  else if (dtype == "<i2")
    AppendAs<int16_t>(b, n, out);
  else if (dtype == "<u2")
    AppendAs<uint16_t>(b, n, out);
  else if (dtype == "<i4")
    AppendAs<int32_t>(b, n, out);
  else if (dtype == "<u4")
    AppendAs<uint32_t>(b, n, out);
  else if (dtype == "<i8")
    AppendAs<int64_t>(b, n, out);
  else if (dtype == "<u8")
    AppendAs<uint64_t>(b, n, out);
  else if (dtype == "<f4")
    AppendAs<float>(b, n, out);
  else if (dtype == "<f8")
    AppendAs<double>(b, n, out);
  else
    CheckFailed(__FILE__, __LINE__, "unchecked dtype " + dtype);
  return out;
}

NpyArray ReadNpy(const std::string& path) {
  const uint64_t file_bytes = RequireRegularFile(path, "NPY file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot open '" + path + "'");
  char magic[8];
  if (!in.read(magic, 8) || std::memcmp(magic, "\x93NUMPY", 6) != 0)
    throw Error(path + ": not an NPY file (no \\x93NUMPY magic)");
  const int major = static_cast<uint8_t>(magic[6]);
  uint32_t header_len = 0;
  uint64_t prefix = 0;
  if (major == 1) {
    uint8_t len[2];
    if (!in.read(reinterpret_cast<char*>(len), 2)) throw Error(path + ": truncated NPY header");
    header_len = len[0] | (len[1] << 8);
    prefix = 10;
  } else if (major == 2 || major == 3) {
    uint8_t len[4];
    if (!in.read(reinterpret_cast<char*>(len), 4)) throw Error(path + ": truncated NPY header");
    header_len = len[0] | (len[1] << 8) | (len[2] << 16) | (static_cast<uint32_t>(len[3]) << 24);
    prefix = 12;
  } else {
    throw Error(path + ": unsupported NPY format version " + std::to_string(major));
  }
  // A header is a short dictionary; anything near the file's size or past a megabyte is not
  // one, and must not be allocated.
  constexpr uint32_t kMaxHeader = 1u << 20;
  if (header_len > kMaxHeader || prefix + header_len > file_bytes)
    throw Error(path + ": NPY header length " + std::to_string(header_len) +
                " is impossible (the file has " + std::to_string(file_bytes) + " bytes)");
  std::string header(header_len, '\0');
  if (!in.read(header.data(), header_len)) throw Error(path + ": truncated NPY header");

  NpyArray a;
  const auto descr = Delimited(header, ValueOf(header, "descr"), '\'', '\'');
  if (!descr) throw Error(path + ": NPY header has no 'descr'");
  a.dtype = *descr;
  const size_t order = ValueOf(header, "fortran_order");
  if (order != std::string::npos && header.compare(order, 4, "True") == 0)
    throw Error(path + ": Fortran-ordered NPY arrays are not supported; save with C order");
  const auto shape = Delimited(header, ValueOf(header, "shape"), '(', ')');
  if (!shape) throw Error(path + ": NPY header has no 'shape'");
  const std::string dims = *shape;
  std::istringstream ds(dims);
  std::string item;
  uint64_t bytes = static_cast<uint64_t>(ElementSize(a.dtype, path));
  while (std::getline(ds, item, ',')) {
    if (item.find_first_not_of(" ") == std::string::npos) continue;
    size_t used = 0;
    try {
      a.shape.push_back(std::stoll(item, &used));
    } catch (const std::exception&) {
      throw Error(path + ": bad NPY shape '(" + dims + ")'");
    }
    if (item.find_first_not_of(" ", used) != std::string::npos)
      throw Error(path + ": bad NPY shape '(" + dims + ")'");
    if (a.shape.back() < 0) throw Error(path + ": negative NPY dimension in '(" + dims + ")'");
    if (__builtin_mul_overflow(bytes, static_cast<uint64_t>(a.shape.back()), &bytes))
      throw Error(path + ": NPY shape '(" + dims + ")' is too large to address");
  }
  const uint64_t data_start = prefix + header_len;
  if (file_bytes - data_start != bytes)
    throw Error(path + ": NPY data has " + std::to_string(file_bytes - data_start) +
                " bytes, but its shape (" + dims + ") and dtype " + a.dtype + " need " +
                std::to_string(bytes));
  a.bytes.resize(static_cast<size_t>(bytes));
  if (!in.read(reinterpret_cast<char*>(a.bytes.data()), static_cast<std::streamsize>(bytes)))
    throw Error(path + ": error reading " + std::to_string(bytes) + " bytes of NPY data");
  return a;
}

void WriteNpy(const std::string& path, const std::string& dtype, const std::vector<int64_t>& shape,
              const void* data, size_t bytes) {
  std::string dims;
  for (int64_t s : shape) dims += std::to_string(s) + ", ";
  if (shape.size() > 1)
    dims.resize(dims.size() - 2);  // "(n,)" for one dimension
  else if (shape.size() == 1)
    dims.resize(dims.size() - 1);
  std::string header =
      "{'descr': '" + dtype + "', 'fortran_order': False, 'shape': (" + dims + "), }";
  // Magic (6) + version (2) + length (2) + header + '\n', padded to a multiple of 64.
  const size_t total = 10 + header.size() + 1;
  header.append((64 - total % 64) % 64, ' ');
  header += '\n';
  AtomicFile out(path);
  const uint16_t len = static_cast<uint16_t>(header.size());
  out.Write("\x93NUMPY\x01\x00", 8);
  const char len_bytes[2] = {static_cast<char>(len & 0xff), static_cast<char>(len >> 8)};
  out.Write(len_bytes, 2);
  out.Write(header);
  out.Write(data, bytes);
  out.Commit();
}

template <typename T>
void WriteNpy(const std::string& path, const Grid3<T>& grid) {
  const Extent3& e = grid.extent();
  WriteNpy(path, NpyDtype<T>(), {e.nz, e.ny, e.nx}, grid.data(),
           static_cast<size_t>(grid.size()) * sizeof(T));
}

template void WriteNpy(const std::string&, const Grid3<uint8_t>&);
template void WriteNpy(const std::string&, const Grid3<float>&);
template void WriteNpy(const std::string&, const Grid3<double>&);

void WriteNpy(const std::string& path, const std::vector<double>& values,
              const std::vector<int64_t>& shape) {
  int64_t n = 1;
  for (int64_t s : shape) n *= s;
  STEREOBS_CHECK_EQ(n, static_cast<int64_t>(values.size()));
  WriteNpy(path, "<f8", shape, values.data(), values.size() * sizeof(double));
}

}  // namespace stereobs::io
