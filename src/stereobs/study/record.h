// What a task's finished point gives the results (study/results.h), and what the study's
// comparisons learn from it. A record is made by the task's finish (study/task.h) from the
// point's complete partial alone, so that one process, MPI rank 0, a resumed run and a merge
// of shards write the same files from the same bytes.
//
//   std::unique_ptr<PointRecord> record = point_task.Finish(partial);
//   record->Check();                                  // before anything is written
//   nlohmann::json entry = record->Write(dir, "points/003", 3, point, config);
#pragma once

#include <nlohmann/json.hpp>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "stereobs/core/config.h"

namespace stereobs::study {

class PointRecord {
 public:
  virtual ~PointRecord() = default;
  // An Error when a number the record would hold is NaN or infinite.
  virtual void Check() const {}
  // Writes the point's files under dir / name (created) and returns its entry of
  // results.json's points, without what the study adds (index, parameters, label, directory,
  // images, seconds).
  virtual nlohmann::json Write(const std::filesystem::path& dir, const std::string& name,
                               size_t index, const SweepPoint& point,
                               const Config& config) const = 0;
  // Its rows of the task's table file (summary.csv, estimation.csv), each ending in '\n'.
  virtual std::vector<std::string> TableRows(size_t index, const SweepPoint& point) const = 0;
  // Its console table, and its warning (empty when none).
  virtual std::string ConsoleTable(const SweepPoint& point) const = 0;
  virtual std::string Warning(const SweepPoint& point) const = 0;
  // The images the point rendered.
  virtual int64_t images() const = 0;
};

// A study's comparisons, as its points finish (study/comparisons.h for detection's).
class TaskComparisons {
 public:
  virtual ~TaskComparisons() = default;
  // Compares the point with the others as the task defines; returns the position of its first
  // new comparison.
  virtual size_t AddPoint(size_t index, const SweepPoint& point, const PointRecord& record) = 0;
  virtual nlohmann::json ToJson() const = 0;
  // comparisons.csv; empty: the task writes none.
  virtual std::string ToCsv() const = 0;
  // The console lines of the comparisons from position `first` on.
  virtual std::string Format(size_t first) const = 0;
};

}  // namespace stereobs::study
