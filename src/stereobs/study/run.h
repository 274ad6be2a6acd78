// A whole study, every sweep point in turn, into a results directory: what `stereobs run` and
// the Python module's run() share. Each point is built, run, checked and saved as it finishes
// (study/results.h); a point that fails with an Error is recorded and the run goes on; a stop
// request ends the run after the image in progress.
//
//   const int64_t images = CheckStudy(config, threads);   // before any output is opened
//   StudyResults results(dir, config, threads);
//   RunStudyPoints(config, results, &progress, &stop, on_point);
#pragma once

#include <atomic>
#include <cstddef>
#include <functional>
#include <string>

#include "stereobs/core/config.h"
#include "stereobs/core/progress.h"
#include "stereobs/study/results.h"

namespace stereobs::study {

// Builds every sweep point's pipeline and checks its memory on `threads` threads (an Error
// naming the keys when it would not fit); returns the images the whole study processes.
int64_t CheckStudy(const Config& config, int threads);

// What the caller hears after each point.
struct PointOutcome {
  size_t index = 0;
  const SweepPoint* point = nullptr;
  bool failed = false;
  std::string error;        // when failed
  std::string table;        // the point's console table (FormatPointTable)
  std::string comparisons;  // its comparisons' lines
  std::string warning;      // ClipWarning, when its backgrounds clip
};

// Runs the points in order into `results`; returns false when `stop` ended the run early.
bool RunStudyPoints(const Config& config, StudyResults& results, ProgressReporter* progress,
                    const std::atomic<bool>* stop,
                    const std::function<void(const PointOutcome&)>& on_point = {});

}  // namespace stereobs::study
