#include "stereobs/study/partial_file.h"

#include "stereobs/core/error.h"
#include "stereobs/core/files.h"
#include "stereobs/core/memory.h"

namespace stereobs::study {
namespace {

namespace fs = std::filesystem;

constexpr const char* kMagic = "stereobs partial 2\n";

int64_t UnitsIn(const std::vector<UnitRange>& ranges) {
  int64_t n = 0;
  for (const UnitRange& r : ranges) n += r.end - r.begin;
  return n;
}

}  // namespace

std::string PartialIdentity(const std::string& config_toml) {
  return std::string(kMagic) + STEREOBS_VERSION + "\n" + config_toml;
}

PartialFileWriter::PartialFileWriter(const fs::path& path, const std::string& identity,
                                     size_t point, double seconds, const Extent3& extent,
                                     const TaskPartial& partial, std::vector<UnitRange> ranges)
    : file_(path.string()), ranges_(std::move(ranges)), left_(UnitsIn(ranges_)) {
  ByteWriter header;
  header.PutString(identity);
  header.Put<uint64_t>(point);
  header.Put<double>(seconds);
  for (int64_t n : {extent.nx, extent.ny, extent.nz}) header.Put<int64_t>(n);
  Piece(header);
  ByteWriter body;
  partial.Write(body);
  body.Put<uint64_t>(ranges_.size());
  for (const UnitRange& r : ranges_) {
    body.Put<uint64_t>(r.phase);
    body.Put<int64_t>(r.begin);
    body.Put<int64_t>(r.end);
  }
  Piece(body);
}

void PartialFileWriter::Piece(const ByteWriter& w) {
  const uint64_t n = w.bytes().size(), sum = Checksum64(w.bytes());
  file_.Write(&n, sizeof n);
  file_.Write(w.bytes());
  file_.Write(&sum, sizeof sum);
}

void PartialFileWriter::Add(const UnitResult& result) {
  if (left_ <= 0) throw Error("more units than the file's ranges hold");
  ByteWriter w(std::move(buffer_));
  result.Write(w);
  Piece(w);
  buffer_ = w.Take();
  --left_;
}

void PartialFileWriter::Commit() {
  if (left_ != 0) throw Error("a partial file's units are missing");
  file_.Commit();
}

PartialFileReader::PartialFileReader(const fs::path& path, const std::string& identity,
                                     size_t point)
    : left_(RequireRegularFile(path.string(), "partial file")) {
  what_ = '\'';
  what_ += path.string();
  what_ += '\'';
  in_.open(path, std::ios::binary);
  if (!in_) throw Error("cannot read " + what_);
  ByteReader r(NextPiece(), what_);
  if (r.GetString() != identity)
    r.Fail("it was saved by another version of stereobs or for another configuration");
  if (r.Get<uint64_t>() != point) r.Fail("it is another point's");
  seconds_ = r.Get<double>();
  extent_.nx = r.Get<int64_t>();
  extent_.ny = r.Get<int64_t>();
  extent_.nz = r.Get<int64_t>();
  if (extent_.nx < 1 || extent_.ny < 1 || extent_.nz < 1) r.Fail("an empty volume");
  r.ExpectEnd();
}

std::unique_ptr<TaskPartial> PartialFileReader::ReadPartial(const PointTask& task) {
  if (partial_read_) Fail("its partial read twice");
  partial_read_ = true;
  ByteReader r(NextPiece(), what_);
  std::unique_ptr<TaskPartial> partial = task.NewPartial();
  partial->Read(r, task.plan());
  const uint64_t n = r.Get<uint64_t>();
  if (n > task.plan().phases.size()) r.Fail("more unit ranges than phases");
  for (uint64_t k = 0; k < n; ++k) {
    UnitRange u;
    u.phase = r.Get<uint64_t>();
    u.begin = r.Get<int64_t>();
    u.end = r.Get<int64_t>();
    if (u.phase >= task.plan().phases.size() || u.begin < 0 || u.end < u.begin ||
        u.end > task.plan().phases[u.phase].units())
      r.Fail("a range of units that does not fit this point's work");
    ranges_.push_back(u);
  }
  r.ExpectEnd();
  return partial;
}

std::unique_ptr<UnitResult> PartialFileReader::NextUnit(const PointTask& task, size_t phase) {
  ByteReader r(NextPiece(), what_);
  std::unique_ptr<UnitResult> unit = task.ReadUnit(phase, r);
  r.ExpectEnd();
  return unit;
}

void PartialFileReader::ExpectEnd() {
  if (left_ != 0 || in_.peek() != std::char_traits<char>::eof()) Fail("more bytes than expected");
}

void PartialFileReader::Fail(const std::string& why) const {
  throw Error(what_ + " is damaged or from another version of stereobs: " + why);
}

std::string_view PartialFileReader::NextPiece() {
  uint64_t n = 0, sum = 0;
  Read(&n, sizeof n);
  if (n > left_) Fail("a piece longer than the bytes left");
  RequireMemory(n, what_, "free memory");
  buffer_.resize(n);
  Read(buffer_.data(), n);
  Read(&sum, sizeof sum);
  if (Checksum64(buffer_) != sum) Fail("a piece's checksum does not match its contents");
  return buffer_;
}

void PartialFileReader::Read(void* to, uint64_t n) {
  if (n > left_) Fail("it ends early");
  in_.read(static_cast<char*>(to), static_cast<std::streamsize>(n));
  if (static_cast<uint64_t>(in_.gcount()) != n) Fail("it ends early");
  left_ -= n;
}

}  // namespace stereobs::study
