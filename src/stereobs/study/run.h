// A whole study, every sweep point in turn, into a results directory: what `stereobs run` and
// the Python module's run() share. Each point is built, run, checked and saved as it finishes
// (study/results.h); a point that fails with an Error is recorded and the run goes on; a stop
// request ends the run after the round of images in progress.
//
// The loop is the same for every task (study/task.h): a point runs in rounds (AdvancePoint):
// each round, every rank of the communicator runs its share of the next units of the task's
// phase, and rank 0 folds their results in unit order. The results are the same bytes on any
// number of ranks and threads. Between rounds, rank 0 may checkpoint the point's partial
// (study/checkpoint.h), from which a resumed run goes on as if never stopped.
//
//   const int64_t images = CheckStudy(config, threads);   // before any output is opened
//   StudyResults results(dir, config, threads);
//   RunStudyPoints(config, results, &progress, &stop, on_point);
#pragma once

#include <atomic>
#include <cstddef>
#include <functional>
#include <memory>
#include <string>

#include "stereobs/core/bytes.h"
#include "stereobs/core/config.h"
#include "stereobs/core/progress.h"
#include "stereobs/study/communicator.h"
#include "stereobs/study/results.h"
#include "stereobs/study/task.h"

namespace stereobs::study {

class CheckpointStore;

// Builds every sweep point's task and checks its memory on `threads` threads (an Error naming
// the keys when it would not fit); returns the images the whole study processes.
int64_t CheckStudy(const Config& config, int threads);

// Training groups each rank trains per round: observer's batch of 8, or one per thread.
int64_t GroupsPerRound();

struct PointControl {
  ProgressReporter* progress = nullptr;  // rank 0's, for the whole job
  const std::atomic<bool>* stop = nullptr;
  // Called at rank 0 between rounds, at most every `checkpoint_seconds`, and when stopped.
  std::function<void(const TaskPartial&)> checkpoint;
  double checkpoint_seconds = 300;
};

// Runs the rest of a point over `comm`'s ranks from `state` (rank 0's: fresh, or read from a
// checkpoint or a shard; other ranks' is not used). Returns true when done (rank 0's state
// complete), false when a stop request seen by any rank ended it between rounds. An Error on
// any rank is a CollectiveError on all.
//
// Each round of a phase deals its next units round-robin: rank r runs units base + r,
// base + r + ranks, ... The results reach rank 0 and are folded in unit order (small results
// in one message per rank, large ones unit by unit), so the partial is the same bits on any
// number of ranks and threads. A phase that needs a context gets it from rank 0's fold of the
// phases before, broadcast as bytes.
bool AdvancePoint(const PointTask& task, Communicator& comm, TaskPartial& state,
                  const PointControl& control);

// Units [begin, end) of `phase` in this process, handed to `each` in unit order (with their
// results, before they are folded), in rounds of the phase's units_per_round; false when
// stopped. What a shard of an array job runs.
bool RunUnits(const PointTask& task, size_t phase, const PhaseContext* context, int64_t begin,
              int64_t end, ProgressReporter* progress, const std::atomic<bool>* stop,
              const std::function<void(int64_t, const UnitResult&)>& each);

// The images of the whole study, from its plans alone.
int64_t StudyImages(const Config& config);

// What the caller hears after each point.
struct PointOutcome {
  size_t index = 0;
  const SweepPoint* point = nullptr;
  bool failed = false;
  std::string error;        // when failed
  std::string table;        // the point's console table (FormatPointTable)
  std::string comparisons;  // its comparisons' lines
  std::string warning;      // PointWarning, when its backgrounds clip
};

struct RunSettings {
  Communicator* comm = nullptr;            // null: this process alone
  CheckpointStore* checkpoints = nullptr;  // null: no checkpoints
  double checkpoint_seconds = 300;
};

// Rank 0's end of point k: its record from its complete partial, checked and recorded in
// `results` (a failed point when any of it is an Error). Returns what the caller shows.
PointOutcome RecordPoint(const PointTask& task, const TaskPartial& partial, size_t k,
                         const SweepPoint& point, StudyResults& results, double seconds);
// A point that failed with `error`, recorded in `results`.
PointOutcome RecordFailure(size_t k, const SweepPoint& point, const std::string& error,
                           StudyResults& results);

// Runs the points in order into `results` (rank 0's; other ranks pass null); returns false
// when a stop request ended the run early. With checkpoints, a point already finished there is
// read back instead of run, and one begun goes on from its state.
bool RunStudyPoints(const Config& config, StudyResults* results, ProgressReporter* progress,
                    const std::atomic<bool>* stop,
                    const std::function<void(const PointOutcome&)>& on_point = {},
                    const RunSettings& settings = {});

}  // namespace stereobs::study
