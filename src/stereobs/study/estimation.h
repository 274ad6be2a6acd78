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
//   EstimationResult r = RunEstimation(config, &progress, stop);
#pragma once

#include <Eigen/Dense>
#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include "stereobs/core/config.h"
#include "stereobs/core/progress.h"
#include "stereobs/stats/estimation.h"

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

// One sweep point's estimation study. With `stop`, returns early (complete = false).
EstimationResult RunEstimation(const Config& config, ProgressReporter* progress = nullptr,
                               const std::atomic<bool>* stop = nullptr);
// The images RunEstimation renders.
int64_t EstimationImages(const Config& config);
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
  stats::MseDifference difference;  // MSE of a minus MSE of b, depth
};
std::vector<EstimationComparison> CompareWithinPoint(const EstimationResult& result,
                                                     double confidence);

// An estimator's efficiency at reference depth j: the bound (others unknown) over its mean
// squared error there; 0 when either is not available.
double Efficiency(const ViewEstimation& view, size_t j);

// The console table of one point.
std::string FormatEstimationTable(const EstimationResult& result);

// Runs every sweep point of an estimation study into `dir`: results.json (task "estimation",
// rewritten after each point, "complete": false until the end), estimation.csv, and each
// point's estimates and true parameters as NPY files under points/NNN/; every file atomic.
// `on_point` sees each finished point. False when `stop` ended it early.
bool RunEstimationStudy(const Config& config, const std::string& dir, int threads,
                        ProgressReporter* progress, const std::atomic<bool>* stop,
                        const std::function<void(size_t, const EstimationResult&)>& on_point);

}  // namespace stereobs::study
