// The estimation task (study.task = "estimation"): how well can the signal's depth be told from
// each input, with and without stereo? docs/estimation.md.
//
// Every image holds the signal at its own parameters: depth, and the lateral offset and
// amplitude when their ranges have width (nuisance parameters), drawn from the image's own
// stream, so that any image can be made alone and the same index is the same background at
// every parameter. For each input (stereo pair, left eye, right eye, volume):
//   - the Fisher information and Cramer-Rao bound at `estimation.points` reference depths
//     (the other parameters at the centres of their ranges), from the covariance of N images
//     there and the paired finite differences (g(theta + h e_k) - g(theta - h e_k)) / 2h on the
//     same backgrounds (stats/estimation.h): the bound on depth alone and with the other
//     parameters unknown;
//   - the stereo pair's bound against each eye's, depth by depth, with a joint interval;
//   - the linear (Wiener) estimator trained on images with known, random parameters, and the
//     maximum-likelihood estimator of all parameters jointly on a smooth model of the mean
//     (stats::SmoothMeanModel from the reference depths), its covariance from the training
//     images' residuals; both tested on held-out images: bias and RMSE overall and by true
//     depth.
//
// A task of the study loop (study/task.h), with three phases: reference (the images at each
// reference depth, folded depth by depth into its bound and its part of the mean model), train
// (the images with random parameters: the linear estimator's joint moments, the residuals of
// the mean model) and test (each held-out image's estimates, with the estimators of the fold as
// context). Shard passes: "train" (reference and train), "test".
//
//   EstimationResult r = RunEstimation(config, &progress, stop);   // one point, one process
#pragma once

#include <Eigen/Dense>
#include <atomic>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "stereobs/core/config.h"
#include "stereobs/core/progress.h"
#include "stereobs/object/object_model.h"
#include "stereobs/stats/comparison.h"
#include "stereobs/stats/estimation.h"
#include "stereobs/study/pipeline.h"
#include "stereobs/study/record.h"
#include "stereobs/study/task.h"

namespace stereobs::study {

void AddEstimationKeys(Schema& schema);
bool IsEstimation(const Config& config);

// One estimated parameter: its configuration key and range.
struct EstimationParameter {
  std::string name;  // "depth", "offset_x", "amplitude"
  std::string key;   // "signal.depth", ...
  double lo = 0, hi = 0;
  double centre() const { return (lo + hi) / 2; }
  double half_width() const { return (hi - lo) / 2; }
};

struct EstimationSettings {
  std::vector<EstimationParameter> parameters;  // depth first, then the random nuisances
  std::vector<std::string> views;               // stereo, left, right, volume
  int64_t points = 5;                           // reference depths
  int64_t images_per_point = 1000;
  int64_t train = 2000, test = 1000;
  double step = 0.25;  // h of the finite differences, in each parameter's units
  double confidence = 0.95;
};
EstimationSettings ReadEstimationSettings(const Config& config);

// One input's results.
struct ViewEstimation {
  std::string view;
  int64_t dimension = 0;
  std::vector<stats::CramerRaoBound> depth_alone, depth_marginal;    // per reference depth
  std::vector<Eigen::MatrixXd> information;                          // corrected J, per depth
  stats::EstimationError wiener, ml;                                 // depth, all test images
  std::vector<stats::EstimationError> wiener_by_depth, ml_by_depth;  // nearest reference depth
  std::vector<double> wiener_estimates, ml_estimates;                // depth of each test image
  int64_t ml_dof = 0;  // degrees of freedom of the maximum-likelihood estimator's covariance
};

// The stereo pair's bound on depth (others unknown) over one eye's, per reference depth.
struct StereoGain {
  std::string eye;
  std::vector<stats::BoundRatio> by_depth;
};

struct EstimationResult {
  std::vector<std::string> parameters;  // names
  std::vector<double> reference_depths;
  std::vector<std::vector<double>> truths;  // [parameter][test image]
  std::vector<ViewEstimation> views;
  std::vector<StereoGain> stereo_gain;  // one per eye, when the stereo pair is an input too
  double confidence = 0.95;             // observer.confidence
  int64_t images = 0;                   // rendered
  bool complete = true;
};

const Task& EstimationTask();
// The phases of a point with these settings.
TaskPlan EstimationPlan(const EstimationSettings& settings);

// One sweep point of the estimation task.
class EstimationPoint final : public PointTask {
 public:
  explicit EstimationPoint(const Config& config, const ImageData& data = {});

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
  EstimationResult Result(const TaskPartial& partial) const;
  const EstimationSettings& settings() const { return settings_; }
  const std::vector<double>& reference_depths() const { return reference_depths_; }
  const std::vector<double>& centre() const { return centre_; }
  // The number of values input v (settings().views[v]) has.
  int64_t Dimension(size_t v) const;

 private:
  // The model with the signal at parameters theta, in the same backgrounds.
  object::ObjectModel ModelAt(const std::vector<double>& theta) const;
  // The random parameters of image `index` (training and test images), from its own stream.
  std::vector<double> Draw(int64_t index) const;
  // Degrees of freedom of the maximum-likelihood estimator's covariance.
  int64_t MlDof() const;

  Config config_;
  EstimationSettings settings_;
  std::vector<double> centre_;
  StudyPipeline pipeline_;
  uint64_t seed_;
  std::vector<double> reference_depths_;
  // [reference depth][setting]: the models each reference image is rendered with.
  std::vector<StudyPipeline::SignalSet> reference_models_;
  TaskPlan plan_;
};

// One sweep point's estimation study, in this process. With `stop`, returns early
// (complete = false).
EstimationResult RunEstimation(const Config& config, ProgressReporter* progress = nullptr,
                               const std::atomic<bool>* stop = nullptr);
// Everything RunEstimation checks before its work, without rendering: the scene, renderer,
// display and observers fit, the volume input has a volume observer to place its cube, and
// each input's image counts suffice for its dimension (a covariance from more than p + 2
// images at each reference depth, a linear estimator from more than p + m + 1 training images).
// A config.Fail naming the key otherwise.
void CheckEstimation(const Config& config);
// Each reference image is rendered at the reference parameters, at +- h in each parameter, and
// at each nuisance's range ends where they are not the +- h ones: EndModels(s)[k] is the index
// of nuisance k's + end among those renders (the - end follows it).
std::vector<size_t> EndModels(const EstimationSettings& settings);
size_t ModelsPerReferenceImage(const EstimationSettings& settings);

// A paired comparison of two inputs' estimators within a point: stereo against each eye.
struct EstimationComparison {
  std::string a, b, estimator;
  stats::Difference difference;  // MSE of a minus MSE of b, depth
};
std::vector<EstimationComparison> CompareWithinPoint(const EstimationResult& result,
                                                     double confidence);

// An estimator's efficiency at reference depth j: the bound (others unknown) over its mean
// squared error there; 0 when either is not available.
double Efficiency(const ViewEstimation& view, size_t j);

// The console table of one point.
std::string FormatEstimationTable(const EstimationResult& result);

// A finished estimation point, as results.json, estimation.csv and its files (each input's
// estimates and the true parameters, as NPY under points/NNN/) hold it.
class EstimationRecord final : public PointRecord {
 public:
  explicit EstimationRecord(EstimationResult result) : result_(std::move(result)) {}
  void Check() const override;
  nlohmann::json Write(const std::filesystem::path& dir, const std::string& name, size_t index,
                       const SweepPoint& point, const Config& config) const override;
  std::vector<std::string> TableRows(size_t index, const SweepPoint& point) const override;
  std::string ConsoleTable(const SweepPoint& point) const override;
  std::string Warning(const SweepPoint&) const override { return ""; }
  int64_t images() const override { return result_.images; }
  const EstimationResult& result() const { return result_; }

 private:
  EstimationResult result_;
};

// The estimation study's comparisons: within each point, stereo against each eye (paired, the
// same images); each point against the reference point (compare.reference), input by input,
// paired by detection's rule (study/comparisons.h KeepsImagesPaired); every p-value
// Holm-adjusted over all of them.
class EstimationComparisons final : public TaskComparisons {
 public:
  explicit EstimationComparisons(const Config& config);
  size_t AddPoint(size_t index, const SweepPoint& point, const PointRecord& record) override;
  nlohmann::json ToJson() const override;
  std::string ToCsv() const override { return ""; }
  // The point's table already shows its comparisons.
  std::string Format(size_t) const override { return ""; }

 private:
  struct Entry {
    bool between_points = false;
    size_t point = 0, other_point = 0;
    std::string a, b, estimator, unpaired_because;
    stats::Difference difference;
  };
  void CompareWithReference(size_t index, const EstimationResult& result);

  std::vector<SweepPoint> points_;
  size_t reference_;
  double confidence_;
  std::optional<EstimationResult> reference_result_;
  std::map<size_t, EstimationResult> waiting_;  // finished before the reference
  std::vector<Entry> comparisons_;
};

}  // namespace stereobs::study
