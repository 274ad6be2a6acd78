// A whole study, every sweep point in turn, into a results directory: what `stereobs run` and
// the Python module's run() share. Each point is built, run, checked and saved as it finishes
// (study/results.h); a point that fails with an Error is recorded and the run goes on; a stop
// request ends the run after the round of images in progress.
//
// A point runs in rounds (AdvancePoint): each round, every rank of the communicator trains its
// share of the next training groups, or scores its share of the next test images, and rank 0
// folds the groups and places the statistics in index order. The results are the same bytes
// on any number of ranks and threads. Between rounds, rank 0 may checkpoint the point's state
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
#include "stereobs/study/pipeline.h"
#include "stereobs/study/results.h"

namespace stereobs::study {

class CheckpointStore;

// Builds every sweep point's pipeline and checks its memory on `threads` threads (an Error
// naming the keys when it would not fit); returns the images the whole study processes.
int64_t CheckStudy(const Config& config, int threads);

// How far a point has got: the fold of its first training groups, and the statistics of its
// first test images. Rank 0 holds it; it is what a checkpoint saves.
struct PointState {
  TrainingPartial training;         // the fold of groups [0, training.groups)
  int64_t tested = 0;               // test images [0, tested) are scored
  observer::Statistics statistics;  // [observer][class][test image]

  static PointState Fresh(const StudyPipeline& pipeline);
  bool trained(const StudyPipeline& p) const { return training.groups == p.TrainingGroups(); }
  bool done(const StudyPipeline& p) const { return trained(p) && tested == p.split().test; }
  void Write(ByteWriter& w) const;
  // An Error when the bytes are not a state of this pipeline's point.
  static PointState Read(ByteReader& r, const StudyPipeline& pipeline);
};

// Test statistics [observer][class][begin .. end) as bytes, and back into the same slots (an
// Error when the bytes hold another range).
void WriteStatistics(ByteWriter& w, const observer::Statistics& s, int64_t begin, int64_t end);
void ReadStatistics(ByteReader& r, observer::Statistics& s, int64_t begin, int64_t end);

// Training groups each rank trains per round: observer's batch of 8, or one per thread.
int64_t GroupsPerRound();
// Test images each rank scores per round: enough to keep its threads busy, few enough that
// progress and checkpoints stay fresh.
inline constexpr int64_t kTestChunk = 256;

struct PointControl {
  ProgressReporter* progress = nullptr;  // rank 0's, for the whole job
  const std::atomic<bool>* stop = nullptr;
  // Called at rank 0 between rounds, at most every `checkpoint_seconds`, and when stopped.
  std::function<void(const PointState&)> checkpoint;
  double checkpoint_seconds = 300;
};

// Runs the rest of a point over `comm`'s ranks from `state` (rank 0's: fresh, or read from a
// checkpoint). Returns the trained observers when done (state complete at rank 0), null when a
// stop request seen by any rank ended it between rounds. An Error on any rank is a
// CollectiveError on all.
std::unique_ptr<observer::TrainedObservers> AdvancePoint(const StudyPipeline& pipeline,
                                                         Communicator& comm, PointState& state,
                                                         const PointControl& control);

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

// Rank 0's end of point k: its result from the fold of every training group and every test
// statistic, checked, with its example pair, recorded in `results` (a failed point when any of
// it is an Error). Returns what the caller shows.
PointOutcome RecordPoint(const StudyPipeline& pipeline, const observer::TrainedObservers& trained,
                         const TrainingPartial& training, observer::Statistics statistics, size_t k,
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
