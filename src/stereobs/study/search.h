// The search task (study.task = "search"): is the signal there, and where? docs/search.md.
//
// Each signal-present image holds the signal at its own location, drawn uniformly in the search
// region around the signal's nominal centre (object/search_region.h); signal-absent images hold
// none; everything else is the detection task's chain. Every observer of observer.list scans a
// grid of candidate locations over the region (observer/scanning.h):
//   - its template at each candidate depth is trained as the detection task trains it, on the
//     signal-absent training images and the signal-present ones with the signal at that depth
//     and the nominal lateral position, read at that location's regions of interest; at the
//     other lateral positions of that depth the same template reads the regions of interest
//     around their own projections ("shifted": docs/search.md says what it costs);
//   - each location's statistic is normalized to zero mean and unit variance over the
//     signal-absent training images, read again with the templates fixed;
//   - a test image's rating is the largest normalized statistic, its mark the location of it.
// The figures of merit (stats/lroc.h): the LROC area, PCL at chosen false-positive fractions,
// the ROC area of the rating, the AFROC area, and the errors of the marks of detected lesions,
// laterally and in depth; a mark is correct within search.lateral_tolerance and (for inputs
// that see depth: the stereo pair and the volume) search.depth_tolerance.
//
// Phases (study/task.h): example (the example pair with the lesion at present image 0's
// location), train (training groups: each signal-absent image once, each signal-present image
// at every candidate depth), normalize (the absent training images' statistics at every
// location, with the templates as context), test (each test image's rating and mark of every
// observer, with templates and normalization as context). Shard passes: "train", "normalize",
// "test".
#pragma once

#include <nlohmann/json.hpp>

#include <array>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "stereobs/core/config.h"
#include "stereobs/object/search_region.h"
#include "stereobs/stats/lroc.h"
#include "stereobs/study/pipeline.h"
#include "stereobs/study/record.h"
#include "stereobs/study/task.h"

namespace stereobs::study {

void AddSearchKeys(Schema& schema);
bool IsSearch(const Config& config);
const Task& SearchTask();

struct SearchSettings {
  object::SearchRegion region;
  double lateral_step = 1, depth_step = 3;
  // A mark is correct when its lateral distance from the lesion's centre is at most
  // lateral_tolerance and (inputs that see depth) its depth error at most depth_tolerance.
  double lateral_tolerance = 0, depth_tolerance = 0;
  std::vector<double> fpf;   // PCL at these false-positive fractions
  double detection_fpf = 0;  // the errors are of the lesions detected at this FPF
  double confidence = 0.95;
};
// The settings of a point; an Error naming the key when they do not fit (a tolerance below what
// the grid can reach, a region that leaves the volume).
SearchSettings ReadSearchSettings(const Config& config);

// The errors of the marks of the lesions detected at the detection FPF (rated above the
// threshold that as many absent images exceed): lateral distance and depth error (mark minus
// truth, voxels).
struct MarkErrors {
  double threshold = 0;
  std::vector<double> lateral, depth;
};

// One scanning observer's results.
struct SearchObserverResult {
  observer::ObserverSpec spec;
  bool sees_depth = true;                      // localization is scored in depth too
  std::array<std::vector<double>, 2> ratings;  // [absent, present][test image]
  std::array<std::vector<uint32_t>, 2> marks;  // candidate index
  // The ratings as the LROC counts them; scores.localized: each present image's mark within
  // tolerance.
  stats::SearchScores scores;
  stats::AucEstimate lroc, roc, afroc;
  // The same figures with every input scored on its lateral localization alone: what the
  // stereo pair and one eye are compared on (the same task for both).
  stats::SearchScores lateral_scores;
  stats::AucEstimate lroc_lateral;
  std::vector<double> pcl;  // at SearchSettings::fpf
  double pcl_all = 0;       // PCL(1): the share of present images localized
  // Localization of every present image's mark: the share within tolerance laterally and in
  // depth separately.
  double lateral_correct = 0, depth_correct = 0;
  MarkErrors errors;
  stats::OperatingPoints lroc_curve;
};

struct SearchResult {
  SearchSettings settings;
  std::vector<std::array<double, 3>> candidates;  // voxel coordinates
  // Each candidate's projection in each eye (pixels): [candidate][left x, left y, right x, ...]
  std::vector<std::array<double, 4>> projections;
  std::vector<std::array<double, 3>> truths;  // each present test image's lesion centre
  std::vector<SearchObserverResult> observers;
  int64_t first_test = 0, images = 0;
  int64_t depths = 0;  // candidate depths (templates per observer)
  ExamplePair example;
  std::array<double, 3> example_lesion{};  // present image 0's lesion centre
};

class SearchPoint final : public PointTask {
 public:
  explicit SearchPoint(const Config& config, const ImageData& data = {});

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

  SearchResult Result(const TaskPartial& partial) const;
  const StudyPipeline& pipeline() const { return pipeline_; }
  const SearchSettings& settings() const { return settings_; }
  const std::vector<std::array<double, 3>>& candidates() const { return candidates_; }
  // Present image `index`'s lesion centre, voxels.
  std::array<double, 3> Lesion(int64_t index) const;
  int64_t depths() const { return static_cast<int64_t>(depth_models_.size()); }
  // Every observer's statistic at every candidate location of image `key` (of `model`), each
  // with its internal noise, [observer][candidate], with the templates of every depth.
  std::vector<std::vector<double>> Statistics(
      const std::vector<observer::TrainedObservers>& trained, const object::ObjectModel& model,
      const object::ImageKey& key) const;

 private:
  object::ObjectModel PresentModel(int64_t index) const;
  // Image `key` of `model` over the search's window, and candidate g's inputs of it.
  StudyPipeline::Shown Show(const object::ObjectModel& model, const object::ImageKey& key) const;
  observer::ObserverInputs InputsAt(const StudyPipeline::Shown& image, size_t g) const;

  Config config_;
  SearchSettings settings_;
  StudyPipeline pipeline_;
  uint64_t seed_;
  std::array<double, 3> nominal_{};
  std::vector<std::array<double, 3>> candidates_;
  std::vector<std::array<observer::Roi, 2>> rois_;  // [candidate][eye]
  std::vector<observer::VoxelCube> cubes_;          // [candidate], with a volume observer
  std::vector<std::array<double, 4>> projections_;
  std::vector<size_t> depth_of_;                   // [candidate]: its depth's index
  std::vector<size_t> trained_at_;                 // [depth]: the candidate it trains at
  std::vector<object::ObjectModel> depth_models_;  // the signal at each depth, nominal lateral
  render::PixelWindow window_;
  object::VoxelBox region_;
  bool whole_volumes_ = false;
  TaskPlan plan_;
};

class SearchRecord final : public PointRecord {
 public:
  explicit SearchRecord(SearchResult result) : result_(std::move(result)) {}
  void Check() const override;
  nlohmann::json Write(const std::filesystem::path& dir, const std::string& name, size_t index,
                       const SweepPoint& point, const Config& config) const override;
  std::vector<std::string> TableRows(size_t index, const SweepPoint& point) const override;
  std::string ConsoleTable(const SweepPoint& point) const override;
  std::string Warning(const SweepPoint&) const override { return ""; }
  int64_t images() const override { return result_.images; }
  const SearchResult& result() const { return result_; }

 private:
  SearchResult result_;
};

// One point's search on one process.
SearchResult RunSearch(const Config& config, ProgressReporter* progress = nullptr,
                       const std::atomic<bool>* stop = nullptr);

// The comparisons of a search study: within each point, each observer kind's stereo pair
// against each eye (paired differences of the lateral LROC area, both scored on lateral
// localization, and of the ROC area); between each
// point and the reference point, each observer's LROC area (paired when the differing keys keep
// the images: KeepsImagesPaired). Holm-adjusted p-values over the LROC differences.
struct SearchComparison {
  std::string kind;  // "observers" or "points"
  size_t point = 0, other_point = 0;
  std::string observer, other_observer;
  bool paired = true;
  std::string scored;  // "lateral", or "lateral and depth"
  stats::Difference lroc, roc;
  double lroc_adjusted_p = 1;
};

class SearchComparisons final : public TaskComparisons {
 public:
  explicit SearchComparisons(const Config& config);
  size_t AddPoint(size_t index, const SweepPoint& point, const PointRecord& record) override;
  nlohmann::json ToJson() const override;
  std::string ToCsv() const override;
  std::string Format(size_t first) const override;
  const std::vector<SearchComparison>& comparisons() const { return comparisons_; }

 private:
  struct Finished {
    SweepPoint point;
    std::vector<std::string> names;
    std::vector<stats::SearchScores> scores;
    std::vector<bool> sees_depth;
  };
  void Compare(size_t index, const Finished& point);
  void Adjust();

  std::vector<SweepPoint> points_;
  size_t reference_ = 0;
  double confidence_;
  std::optional<Finished> reference_point_;
  std::map<size_t, Finished> waiting_;
  std::vector<SearchComparison> comparisons_;
};

}  // namespace stereobs::study
