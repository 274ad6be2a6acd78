// A study's results as files, for any task (study/task.h): results.json, the task's table
// (summary.csv, estimation.csv), comparisons.csv, and each sweep point's files under points/NNN/
// (its record's: statistics, covariance matrices and example pair for detection). Every file is
// written atomically (io/atomic_file.h), and results.json and summary.csv are rewritten after every
// finished or failed point, marked "complete": false until the run ends, so that whatever stops a
// run leaves every finished point on disk.
//
//   StudyResults results(out.path(), config, threads);
//   results.Save(false);                              // an empty, incomplete study at once
//   results.AddPoint(0, point, record, seconds);
//   results.Save(true);
#pragma once

#include <nlohmann/json.hpp>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "stereobs/core/config.h"
#include "stereobs/study/comparisons.h"
#include "stereobs/study/pipeline.h"
#include "stereobs/study/record.h"
#include "stereobs/study/task.h"

namespace stereobs::study {

// A number for the CSV files: 17 significant digits, so that it reads back as the same double.
std::string CsvNumber(double v);
// The time now as ISO 8601 in UTC, "2026-12-17T10:47:16Z": results.json's saved_at.
std::string UtcNow();

// "display.crosstalk = 0.1, camera.stereo_angle = 2.0"; empty without sweeps.
std::string PointLabel(const SweepPoint& point);
// "points/003", the directory of point 3's files; the point's values as a JSON object.
std::string PointDirectory(size_t index);
nlohmann::json Parameters(const SweepPoint& point);

// The console table of one finished point: each observer's SNR and AUC with intervals.
std::string FormatPointTable(const SweepPoint& point, const StudyResult& result);

// An Error naming the observer and the quantity when a number the results would hold is NaN
// or infinite (statistics that degenerated), so that no result is written as null.
void CheckFinite(const StudyResult& result);

// The fraction of the counted background voxels that were clipped, and the warning a point
// gets when it is above ObjectModel::Clipping::kWarningFraction, or when a display profile's
// luminance was clamped at zero in any pixel, or when training error dominates an observer's
// held-out figures (observer::TrainingWarning); empty otherwise.
double ClippedFraction(const Diagnostics& diagnostics);
std::string PointWarning(const SweepPoint& point, const StudyResult& result);

// How an SNR was corrected for its training size, as results.json and results.csv name it.
const char* CorrectionName(observer::SnrCorrection correction);

// An observer's entry of results.json, without its files (statistics, template).
nlohmann::json ObserverJson(const ObserverResult& result);

// DIR/results.json as StudyResults wrote it, parsed and checked to be a study's (points and
// config_toml), for any task; an Error in words otherwise. `missing` says what the caller
// needs it for ("study to resume").
nlohmann::json ReadResults(const std::string& dir, const std::string& missing);

class StudyResults {
 public:
  StudyResults(std::filesystem::path dir, const Config& config, int threads);

  // Writes the point's files, records it and its comparisons, and saves results.json, the
  // task's table and comparisons.csv. Returns the position of its first new comparison.
  size_t AddPoint(size_t index, const SweepPoint& point, const PointRecord& record, double seconds);
  // Records a point that failed with `error`, and saves.
  void AddFailure(size_t index, const SweepPoint& point, const std::string& error);
  // Rewrites results.json and summary.csv. `stopped` says why a run ended early.
  void Save(bool complete, const std::string& stopped = "");

  // The processes of an MPI run (1 otherwise), recorded beside the threads.
  void set_ranks(int ranks) { ranks_ = ranks; }

  size_t finished() const { return finished_.size(); }
  size_t failed() const { return failed_.size(); }
  int64_t images() const { return images_; }
  const std::filesystem::path& dir() const { return dir_; }
  const TaskComparisons& comparisons() const { return *comparisons_; }

 private:
  std::filesystem::path dir_;
  const Config& config_;
  int threads_;
  int ranks_ = 1;
  size_t total_points_;
  std::chrono::steady_clock::time_point start_;
  nlohmann::json points_ = nlohmann::json::array();
  std::vector<size_t> finished_;
  nlohmann::json failed_ = nlohmann::json::array();
  std::vector<std::string> warnings_;
  std::vector<std::string> table_rows_;
  const Task& task_;
  std::unique_ptr<TaskComparisons> comparisons_;
  nlohmann::json display_profile_;  // the profile's record, read once; null without one
  int64_t images_ = 0;
};

}  // namespace stereobs::study
