// What a task is to the study loop (docs/architecture.md). A task answers one question about
// the imaging chain at each sweep point: detection (is the signal there?), estimation (where is
// it in depth?). The study loop (study/run.h) owns the sweep, the ranks, the shards, the
// checkpoints, the failures and the results files; a task only says what its work is and what
// a unit of it contributes:
//
// - a plan, from the settings alone (TaskPlan): its phases, each of independent units of work,
//   and the images they render; no volume read, no matrix built;
// - a point (PointTask), built from the settings and the image data: each phase's units run
//   anywhere (any rank, any shard, any thread), and their results fold into the point's partial
//   (TaskPartial) in unit order at one place, so that the partial is the same bits however the
//   work was spread; the partial has one serialization, and it is all a checkpoint, a shard or
//   a merge needs;
// - the finish: the point's record (study/record.h) from its complete partial, needing no image
//   data: what the record adds to results.json, its files and its console lines.
//
//   const Task& task = TaskOf(config);
//   TaskPlan plan = task.Plan(config.AtPoint(p));          // cheap
//   std::unique_ptr<PointTask> work = task.Build(config.AtPoint(p));
#pragma once

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "stereobs/core/bytes.h"
#include "stereobs/core/config.h"
#include "stereobs/core/grid.h"
#include "stereobs/core/progress.h"
#include "stereobs/object/object_config.h"

namespace stereobs::study {

class PointRecord;
class TaskComparisons;

// One phase of a point's work: `units` independent units; a unit covers `items_per_unit`
// consecutive items of `items` (the last may cover fewer), each rendering `images_per_item`
// images. A phase may need what the phases before it folded (its context): the detection
// task's templates, the estimation task's mean model and estimators.
struct TaskPhase {
  std::string name;
  int64_t items = 0;
  int64_t items_per_unit = 1;
  int64_t images_per_item = 0;  // counted by the progress and in results.json's images
  bool needs_context = false;
  // Units each rank runs per round: enough to keep its threads busy, few enough that progress
  // and checkpoints stay fresh.
  int64_t units_per_round = 256;
  // Small results go to rank 0 in one message per rank and round; large ones (a training
  // group's moments) one unit at a time, so that rank 0 holds one rank's unit at once.
  bool small_results = true;

  int64_t units() const { return (items + items_per_unit - 1) / items_per_unit; }
  int64_t Images(int64_t begin, int64_t end) const {
    return images_per_item *
           (std::min(items, end * items_per_unit) - std::min(items, begin * items_per_unit));
  }
};

// A shard pass: consecutive phases run together by a shard of an array job, of which only the
// first may need a context (the passes before it give it).
struct TaskPass {
  std::string name;  // "train", "test"; "reference", ...
  size_t first = 0, end = 0;
};

struct TaskPlan {
  std::vector<TaskPhase> phases;
  std::vector<TaskPass> passes;
  int64_t Images() const {
    int64_t n = 0;
    for (const TaskPhase& p : phases) n += p.Images(0, p.units());
    return n;
  }
};

// A unit's result as the task made it: folded where it was made, or sent as bytes.
class UnitResult {
 public:
  virtual ~UnitResult() = default;
  virtual void Write(ByteWriter& w) const = 0;
};

// What a phase's units need from the phases before it, the same at every rank.
class PhaseContext {
 public:
  virtual ~PhaseContext() = default;
};

// A point's work so far: phases [0, phase) complete, units [0, done) of `phase` folded.
class TaskPartial {
 public:
  virtual ~TaskPartial() = default;
  size_t phase = 0;
  int64_t done = 0;
  // The task's accumulators, exactly, and back (an Error when they do not fit the point).
  virtual void WriteBody(ByteWriter& w) const = 0;
  virtual void ReadBody(ByteReader& r) = 0;

  void Write(ByteWriter& w) const;
  // An Error when the bytes are not a partial of `plan`'s point.
  void Read(ByteReader& r, const TaskPlan& plan);
  bool Complete(const TaskPlan& plan) const { return phase == plan.phases.size(); }
  // The images its folded units rendered.
  int64_t Images(const TaskPlan& plan) const;
};

// One sweep point of a task, ready to work.
class PointTask {
 public:
  virtual ~PointTask() = default;
  virtual const TaskPlan& plan() const = 0;
  virtual std::unique_ptr<TaskPartial> NewPartial() const = 0;
  // At rank 0, from the fold of the phases before `phase`: the bytes from which every rank
  // makes `phase`'s context (phases with needs_context).
  virtual std::string ContextBytes(size_t phase, const TaskPartial& folded) const = 0;
  virtual std::unique_ptr<PhaseContext> MakeContext(size_t phase, std::string_view bytes) const = 0;
  // Units `units` of `phase`, in parallel, in their order; empty once `stop` is set (a unit
  // half done is no unit).
  virtual std::vector<std::unique_ptr<UnitResult>> Run(size_t phase, const PhaseContext* context,
                                                       const std::vector<int64_t>& units,
                                                       ProgressReporter* progress,
                                                       const std::atomic<bool>* stop) const = 0;
  virtual std::unique_ptr<UnitResult> ReadUnit(size_t phase, ByteReader& r) const = 0;
  // Folds unit `unit` of `phase`, the next one of `partial` (an Error fails the point).
  virtual void Fold(size_t phase, int64_t unit, const UnitResult& result,
                    TaskPartial& partial) const = 0;
  // The point's record from its complete partial; reads no image data.
  virtual std::unique_ptr<PointRecord> Finish(const TaskPartial& partial) const = 0;
  // The memory a run on `threads` threads needs, checked against what this process may use
  // (an Error naming the keys); `extra`: what the caller holds beside (the comparisons).
  virtual void CheckMemory(int threads, uint64_t extra) const = 0;
  // The volume's extent (a volume file's own, unless volume.size is set).
  virtual Extent3 extent() const = 0;
};

// Whether a point is built to run (its image data read) or only to finish a merge: then no
// volume is read, and a volume file's extent is the one the shards recorded.
using object::ImageData;

// A kind of task: its name (study.task), its plan, its points, its comparisons and its table.
class Task {
 public:
  virtual ~Task() = default;
  virtual std::string name() const = 0;
  // From the point's settings alone; an Error naming the key when they do not fit.
  virtual TaskPlan Plan(const Config& point) const = 0;
  // Everything the task checks before its first image but the memory (config.Fail naming the
  // key): the stages, the regions, the counts.
  virtual void Check(const Config& point) const = 0;
  virtual std::unique_ptr<PointTask> Build(const Config& point, ImageData data = {}) const = 0;
  // The study's comparisons, fed each finished point's record.
  virtual std::unique_ptr<TaskComparisons> NewComparisons(const Config& config) const = 0;
  // The table of every point (summary.csv, estimation.csv): its file name and header.
  virtual std::string TableFile() const = 0;
  virtual std::string TableHeader(const Config& config) const = 0;
  // What results.json says the task is; null for detection, whose files came first.
  virtual nlohmann::json TaskJson() const { return nullptr; }
};

// The task that study.task names.
const Task& TaskOf(const Config& config);

}  // namespace stereobs::study
