// A flat binary form for what processes exchange and what a run checkpoints: numbers in this
// machine's byte order, each array preceded by its length. The reader checks every length
// against what is left, so a truncated or foreign buffer is an Error, never a wild read.
//
//   ByteWriter w;
//   w.Put<int64_t>(n);
//   w.PutArray(v.data(), v.size());
//   ByteReader r(w.bytes(), "the checkpoint of point 3");
//   const int64_t n = r.Get<int64_t>();
//
// What goes to a file is sealed: the payload, then its length, a checksum of it and a tag.
// Unseal refuses a file that was truncated, extended or changed in any byte.
//
//   std::string file_bytes = Seal(w.Take());
//   ByteReader r(Unseal(file_bytes, "the checkpoint 'x/point-000.state'"), ...);
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "stereobs/core/error.h"

namespace stereobs {

class ByteWriter {
 public:
  ByteWriter() = default;
  // Writes into `reuse`'s storage (emptied first): a buffer kept from round to round is not
  // allocated, and its pages not faulted in, again.
  explicit ByteWriter(std::string reuse) : bytes_(std::move(reuse)) { bytes_.clear(); }

  template <typename T>
  void Put(T value) {
    static_assert(std::is_trivially_copyable_v<T>);
    bytes_.append(reinterpret_cast<const char*>(&value), sizeof(T));
  }
  template <typename T>
  void PutArray(const T* values, size_t n) {
    static_assert(std::is_trivially_copyable_v<T>);
    Put<uint64_t>(n);
    if (n > 0) bytes_.append(reinterpret_cast<const char*>(values), n * sizeof(T));
  }
  void PutString(std::string_view s) { PutArray(s.data(), s.size()); }
  void PutVector(const Eigen::VectorXd& v) { PutArray(v.data(), static_cast<size_t>(v.size())); }
  void PutMatrix(const Eigen::MatrixXd& m) {
    Put<int64_t>(m.rows());
    PutArray(m.data(), static_cast<size_t>(m.size()));
  }

  const std::string& bytes() const { return bytes_; }
  std::string Take() { return std::move(bytes_); }

 private:
  std::string bytes_;
};

class ByteReader {
 public:
  // `what` names the buffer in errors.
  ByteReader(std::string_view bytes, std::string what) : rest_(bytes), what_(std::move(what)) {}

  template <typename T>
  T Get() {
    static_assert(std::is_trivially_copyable_v<T>);
    Need(sizeof(T));
    T value;
    std::memcpy(&value, rest_.data(), sizeof(T));
    rest_.remove_prefix(sizeof(T));
    return value;
  }
  template <typename T>
  std::vector<T> GetArray() {
    const uint64_t n = Get<uint64_t>();
    if (n > rest_.size() / sizeof(T)) Fail("an array longer than the bytes left");
    std::vector<T> values(n);
    if (n > 0) std::memcpy(values.data(), rest_.data(), n * sizeof(T));
    rest_.remove_prefix(n * sizeof(T));
    return values;
  }
  std::string GetString() {
    const std::vector<char> c = GetArray<char>();
    return std::string(c.begin(), c.end());
  }
  Eigen::VectorXd GetVector() {
    const std::vector<double> v = GetArray<double>();
    return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
  }
  Eigen::MatrixXd GetMatrix() {
    const int64_t rows = Get<int64_t>();
    const std::vector<double> v = GetArray<double>();
    if (rows < 0 || (rows == 0 ? !v.empty() : v.size() % static_cast<uint64_t>(rows) != 0))
      Fail("a matrix whose size is not a multiple of its rows");
    const int64_t cols = rows == 0 ? 0 : static_cast<int64_t>(v.size()) / rows;
    return Eigen::Map<const Eigen::MatrixXd>(v.data(), rows, cols);
  }
  // Into storage of the size expected: false (nothing read) when the bytes hold another size.
  bool GetVectorInto(Eigen::VectorXd& v) {
    return GetInto(v.data(), static_cast<uint64_t>(v.size()));
  }
  bool GetMatrixInto(Eigen::MatrixXd& m) {
    if (Get<int64_t>() != m.rows()) return false;
    return GetInto(m.data(), static_cast<uint64_t>(m.size()));
  }

  bool done() const { return rest_.empty(); }
  // An Error unless every byte was read.
  void ExpectEnd() const {
    if (!rest_.empty()) Fail(std::to_string(rest_.size()) + " bytes more than expected");
  }
  [[noreturn]] void Fail(const std::string& why) const {
    throw Error(what_ + " is damaged or from another version of stereobs: " + why);
  }

 private:
  bool GetInto(double* values, uint64_t expected) {
    const uint64_t n = Get<uint64_t>();
    if (n != expected) return false;
    if (n > rest_.size() / sizeof(double)) Fail("an array longer than the bytes left");
    if (n > 0) std::memcpy(values, rest_.data(), n * sizeof(double));
    rest_.remove_prefix(n * sizeof(double));
    return true;
  }
  void Need(size_t n) const {
    if (rest_.size() < n) Fail("it ends early");
  }
  std::string_view rest_;
  std::string what_;
};

// A 64-bit checksum of `bytes`. Each step is a bijection of the state for a given word, so
// buffers of the same length that differ in one word (one byte, say) always differ; other
// damage goes unnoticed with probability about 2^-64.
inline uint64_t Checksum64(std::string_view bytes) {
  uint64_t h = 0x9e3779b97f4a7c15ull ^ static_cast<uint64_t>(bytes.size());
  auto mix = [&h](uint64_t word) {
    h = (h ^ word) * 0xff51afd7ed558ccdull;
    h ^= h >> 32;
  };
  size_t i = 0;
  for (; i + 8 <= bytes.size(); i += 8) {
    uint64_t word;
    std::memcpy(&word, bytes.data() + i, 8);
    mix(word);
  }
  if (i < bytes.size()) {
    uint64_t word = 0;
    std::memcpy(&word, bytes.data() + i, bytes.size() - i);
    mix(word);
  }
  mix(0x5bd1e9955bd1e995ull);
  return h;
}

inline constexpr char kSealTag[8] = {'S', 'T', 'B', 'S', 'E', 'A', 'L', '1'};
inline constexpr size_t kSealBytes = 24;  // length, checksum, tag

// `payload` followed by its length, its checksum and the tag.
inline std::string Seal(std::string payload) {
  const uint64_t n = payload.size(), sum = Checksum64(payload);
  payload.append(reinterpret_cast<const char*>(&n), 8);
  payload.append(reinterpret_cast<const char*>(&sum), 8);
  payload.append(kSealTag, 8);
  return payload;
}

// The payload of a sealed buffer; an Error naming `what` when the buffer is not one, or its
// length or checksum does not match.
inline std::string_view Unseal(std::string_view sealed, const std::string& what) {
  auto fail = [&](const std::string& why) {
    return Error(what + " is damaged or from another version of stereobs: " + why);
  };
  if (sealed.size() < kSealBytes ||
      std::memcmp(sealed.data() + sealed.size() - 8, kSealTag, 8) != 0)
    throw fail("it does not end with stereobs's seal (truncated, or not a stereobs file)");
  uint64_t n = 0, sum = 0;
  std::memcpy(&n, sealed.data() + sealed.size() - 24, 8);
  std::memcpy(&sum, sealed.data() + sealed.size() - 16, 8);
  if (n != sealed.size() - kSealBytes)
    throw fail("it holds " + std::to_string(sealed.size() - kSealBytes) +
               " bytes where its seal says " + std::to_string(n));
  const std::string_view payload = sealed.substr(0, n);
  if (Checksum64(payload) != sum) throw fail("its checksum does not match its contents");
  return payload;
}

}  // namespace stereobs
