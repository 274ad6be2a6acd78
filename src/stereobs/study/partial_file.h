// A point's partial work on disk, in one versioned format for every use: a checkpoint (the
// partial of a point begun, study/checkpoint.h), a shard's file (the fold of the passes before
// its own, and the results of its own units, study/shards.h), a finished shard's point.
//
// A file is a sequence of pieces, each its length, its bytes and their checksum, read one at a
// time (a training shard's file holds hundreds of MiB, one group's moments per piece); a piece
// longer than the bytes left, or than the memory allows, is refused before it is read. The first
// piece is the header: the format and stereobs version with the study's configuration (a file of
// another study or version is an Error, never a silent mix), the point, the seconds spent on it
// and the volume's extent (a merge builds the point without reading its volumes); the second the
// partial and the ranges of units whose results follow, one piece each, in order.
//
//   PartialFileWriter out(path, identity, k, seconds, extent, partial, {{1, 0, 40}});
//   for (...) out.Add(unit_result);
//   out.Commit();
//   PartialFileReader in(path, identity, k);
//   auto task = kind.Build(c, {false, in.extent()});
//   std::unique_ptr<TaskPartial> p = in.ReadPartial(*task);
//   while (...) task->Fold(phase, u, *in.NextUnit(*task, phase), *p);
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "stereobs/core/bytes.h"
#include "stereobs/core/grid.h"
#include "stereobs/io/atomic_file.h"
#include "stereobs/study/task.h"

namespace stereobs::study {

// The identity a partial file carries: this format, this stereobs and the study's
// configuration (Config::ToToml).
std::string PartialIdentity(const std::string& config_toml);

// Units [begin, end) of phase `phase`.
struct UnitRange {
  uint64_t phase = 0;
  int64_t begin = 0, end = 0;
};

class PartialFileWriter {
 public:
  PartialFileWriter(const std::filesystem::path& path, const std::string& identity, size_t point,
                    double seconds, const Extent3& extent, const TaskPartial& partial,
                    std::vector<UnitRange> ranges = {});
  // The next unit's result of the ranges, in order.
  void Add(const UnitResult& result);
  // Checks that every unit of the ranges was added, and puts the file in place.
  void Commit();

 private:
  void Piece(const ByteWriter& w);
  io::AtomicFile file_;
  std::vector<UnitRange> ranges_;
  int64_t left_ = 0;  // units still to add
  std::string buffer_;
};

class PartialFileReader {
 public:
  // Reads and checks the header's identity and point; an Error naming the file when it is
  // damaged, of another study or version, or another point's.
  PartialFileReader(const std::filesystem::path& path, const std::string& identity, size_t point);

  double seconds() const { return seconds_; }
  const Extent3& extent() const { return extent_; }
  // The partial (once), then its ranges.
  std::unique_ptr<TaskPartial> ReadPartial(const PointTask& task);
  const std::vector<UnitRange>& ranges() const { return ranges_; }
  // The next unit's result (of `phase`, as the ranges say).
  std::unique_ptr<UnitResult> NextUnit(const PointTask& task, size_t phase);
  // An Error when bytes are left after the last unit.
  void ExpectEnd();
  [[noreturn]] void Fail(const std::string& why) const;
  const std::string& what() const { return what_; }

 private:
  std::string_view NextPiece();
  void Read(void* to, uint64_t n);

  std::string what_;
  uint64_t left_ = 0;  // the file's bytes not yet read
  std::ifstream in_;
  std::string buffer_;
  bool partial_read_ = false;
  double seconds_ = 0;
  Extent3 extent_{};
  std::vector<UnitRange> ranges_;
};

}  // namespace stereobs::study
