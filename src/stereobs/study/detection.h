// The detection task (study.task = "detection", the paper's): is the signal there? Each
// observer's SNR and AUC with their intervals, from templates trained on the signal-present and
// signal-absent training images and tested on held-out ones (study/pipeline.h).
//
// Its phases (study/task.h):
//   example  the example stereo pair as displayed, in bands of rows (StudyPipeline::
//            ExampleBand), one a unit, and what each image's background drew (a collection's
//            volume and sub-volume; with the last band): the finish needs no image data;
//   train    training groups of observer::kTrainingGroup images of each class, each group's
//            moments folded in group order (large results: one group per message);
//   test     test images, each giving every observer's statistic of both classes; its context
//            is the templates, trained from the fold of every group's moments.
// Shard passes: "train" (example and train), "test".
//
//   const DetectionPoint point(pipeline);
//   StudyResult r = point.Result(partial);
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "stereobs/study/pipeline.h"
#include "stereobs/study/record.h"
#include "stereobs/study/task.h"

namespace stereobs::study {

const Task& DetectionTask();

// The train/test split of a point's images from its settings alone (a task's Plan); an Error
// naming study.images_per_class when the counts do not split.
observer::ImageSplit PlannedSplit(const Config& point);

// An example pair as a partial holds it, and back (an Error when the bytes are no pair).
void WriteExamplePair(ByteWriter& w, const ExamplePair& example);
ExamplePair ReadExamplePair(ByteReader& r);

// The example as a partial holds it: the rendered frame while the example phase's bands arrive,
// then the pair as displayed.
struct ExampleState {
  render::StereoPair frame;
  ExamplePair pair;
  // Band `band` of the example of image `key` (the next one, rendered by
  // pipeline.ExampleBand); the last one displays the frame into `pair`. An Error when the band
  // holds other pixels than that band's.
  void Fold(const StudyPipeline& pipeline, const object::ImageKey& key, int64_t band,
            const render::StereoPair& rendered);
  // As bytes after `done` of the pipeline's bands (all of them once the phase is over), and
  // back (an Error when the bytes do not fit).
  void Write(ByteWriter& w, int64_t done, int64_t bands) const;
  void Read(ByteReader& r, int64_t done, const StudyPipeline& pipeline);
};

// An example band as a unit's result holds it, and back.
void WriteExampleBand(ByteWriter& w, const render::StereoPair& band);
render::StereoPair ReadExampleBand(ByteReader& r);

// A detection point's partial: its example, its draws, the fold of its training groups and its
// test statistics.
class DetectionPartial final : public TaskPartial {
 public:
  explicit DetectionPartial(const StudyPipeline& pipeline);
  void WriteBody(ByteWriter& w) const override;
  void ReadBody(ByteReader& r) override;
  // The test images scored so far.
  int64_t tested() const;

  ExampleState example;
  std::vector<std::string> draws;
  TrainingPartial training;
  observer::Statistics statistics;  // [observer][class][test image]

 private:
  const StudyPipeline& pipeline_;
};

class DetectionPoint final : public PointTask {
 public:
  // Over a pipeline that outlives it, or one of its own.
  explicit DetectionPoint(const StudyPipeline& pipeline);
  explicit DetectionPoint(std::unique_ptr<StudyPipeline> pipeline);

  const TaskPlan& plan() const override { return plan_; }
  std::unique_ptr<TaskPartial> NewPartial() const override;
  std::string ContextBytes(size_t phase, const TaskPartial& folded) const override;
  std::unique_ptr<PhaseContext> MakeContext(size_t phase, std::string_view bytes) const override;
  std::vector<std::unique_ptr<UnitResult>> Run(size_t phase, const PhaseContext* context,
                                               const std::vector<int64_t>& units,
                                               ProgressReporter* progress,
                                               const std::atomic<bool>* stop) const override;
  std::unique_ptr<UnitResult> ReadUnit(size_t phase, ByteReader& r) const override;
  void Fold(size_t phase, int64_t unit, const UnitResult& result,
            TaskPartial& partial) const override;
  std::unique_ptr<PointRecord> Finish(const TaskPartial& partial) const override;
  void CheckMemory(int threads, uint64_t extra) const override;
  Extent3 extent() const override { return pipeline_.model().extent(); }

  // The point's result from its complete partial.
  StudyResult Result(const TaskPartial& partial) const;
  const StudyPipeline& pipeline() const { return pipeline_; }

 private:
  std::unique_ptr<StudyPipeline> owned_;
  const StudyPipeline& pipeline_;
  TaskPlan plan_;
};

// A finished detection point: its result and example pair, as results.json and the point's
// files hold them.
class DetectionRecord final : public PointRecord {
 public:
  DetectionRecord(StudyResult result, ExamplePair example)
      : result_(std::move(result)), example_(std::move(example)) {}
  void Check() const override;
  nlohmann::json Write(const std::filesystem::path& dir, const std::string& name, size_t index,
                       const SweepPoint& point, const Config& config) const override;
  std::vector<std::string> TableRows(size_t index, const SweepPoint& point) const override;
  std::string ConsoleTable(const SweepPoint& point) const override;
  std::string Warning(const SweepPoint& point) const override;
  int64_t images() const override { return result_.images; }
  const StudyResult& result() const { return result_; }

 private:
  StudyResult result_;
  ExamplePair example_;
};

}  // namespace stereobs::study
