// Training and testing the observers of a set. The images of each class are split into a
// training and a test part (ObserverSet::Split); the training images' inputs accumulate
// mergeable moments (TrainingMoments) in groups of kTrainingGroup consecutive images merged in
// index order, so the moments are the same bits whether the groups ran on one thread or many;
// the templates are then fixed (TrainedObservers), each test image gives one statistic per
// observer, and Results turns the statistics into SNR and AUC with their intervals.
//
//   TrainingMoments moments = AccumulateTraining(set, inputs_of);   // or group by group
//   TrainedObservers trained(set, moments);
//   double t = trained.Statistic(o, inputs, key);                  // per test image
//   std::vector<ObserverResult> results = trained.Results(std::move(statistics));
#pragma once

#include <Eigen/Dense>
#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "stereobs/object/image_key.h"
#include "stereobs/observer/hotelling.h"
#include "stereobs/observer/observer_set.h"
#include "stereobs/stats/comparison.h"
#include "stereobs/stats/moments.h"
#include "stereobs/stats/snr.h"

namespace stereobs::observer {

// Training images are accumulated in groups of this many consecutive indices per class, each
// group on its own and then merged in index order.
inline constexpr int64_t kTrainingGroup = 16;

// The moments of every observer's features over the training images, per class.
class TrainingMoments {
 public:
  explicit TrainingMoments(const ObserverSet& set);

  void Add(object::Hypothesis h, const ObserverInputs& inputs);
  void Merge(const TrainingMoments& other);
  const stats::ClassMoments& Of(size_t observer, object::Hypothesis h) const {
    return moments_[observer][static_cast<size_t>(h)];
  }

  // Every observer's moments as bytes; Read replaces them, an Error when the bytes do not
  // fit this set's observers.
  void Write(ByteWriter& w) const;
  void Read(ByteReader& r);

 private:
  const ObserverSet* set_;
  std::vector<std::array<stats::ClassMoments, 2>> moments_;
};

// The moments of training images 0 .. train - 1 of both classes, `inputs(key)` giving each
// image's inputs, grouped and merged as the study does (one thread).
TrainingMoments AccumulateTraining(
    const ObserverSet& set, int64_t train,
    const std::function<ObserverInputs(const object::ImageKey&)>& inputs);

// How ObserverResult::snr estimates the observer's SNR: Hotelling-rule observers correct the
// plug-in D^2 (stats/snr.h); the others take the held-out SNR of their trained template.
enum class SnrCorrection { kHotelling, kHeldOut };

// How far training error holds a Hotelling-rule observer's held-out figures below its ideal
// ones (stats/planning.h): the held-out SNR expected from its dimension and training images,
// as a share of the ideal SNR, and the images that would bring it within 5 %.
struct TrainingDiagnostic {
  static constexpr double kWithin = 0.95;  // held-out / ideal SNR counted as close enough
  int64_t dimension = 0;
  std::array<int64_t, 2> train{};  // [absent, present]
  double predicted_ratio = 0;      // expected held-out SNR / ideal SNR
  double observed_ratio = 0;       // held-out SNR / corrected ideal SNR, as measured
  bool dominated = false;          // predicted_ratio < kWithin
  int64_t train_for_within = 0;    // training images per class for predicted_ratio >= kWithin
  int64_t images_per_class_for_within = 0;  // the study.images_per_class that trains on them
};

// What the study reports for one observer.
struct ObserverResult {
  ObserverSpec spec;
  Eigen::Index dimension = 0;
  std::array<int64_t, 2> train{}, test{};  // [absent, present]
  stats::SnrEstimate snr;                  // of the trained template (Hotelling D^2)
  SnrCorrection snr_correction = SnrCorrection::kHotelling;
  // Efficiencies against the Hotelling observer on the same view, signed as the SNR; none
  // without that observer in the list. Each has the same SNR on both sides:
  //   ideal     (SNR / SNR_HO)^2 of the corrected ideal SNRs; only for observers with the
  //             Hotelling correction (snr_correction kHotelling)
  //   held_out  (SNR_held-out / SNR_HO,held-out)^2 of the test statistics' SNRs
  std::optional<double> efficiency_ideal, efficiency_held_out;
  // Hotelling-rule observers tested on held-out images: none for the others (no ideal SNR)
  // and with resubstitution (no held-out images).
  std::optional<TrainingDiagnostic> training;
  stats::AucEstimate auc;                         // from the test statistics
  double statistic_snr = 0;                       // SNR of the test statistics
  stats::Difference held_out;                     // the same, with its interval
  double auc_from_snr = 0;                        // Phi(statistic_snr / sqrt 2)
  std::array<std::vector<double>, 2> statistics;  // test statistics [absent, present]
  Eigen::MatrixXd covariance;                     // pooled covariance of the training inputs
  Eigen::VectorXd template_w;                     // the trained template K^-1 ds, on its inputs
  // The template on the observer's input (pixels, left then right, or voxels), and the channel
  // profiles on it (one matrix per eye for the binocular CHO; none unchannelized). Set by
  // TrainedObservers::Results.
  Eigen::VectorXd input_template;
  std::vector<Eigen::MatrixXd> channels;
};

// One observer's result: its trained template, the pooled covariance and counts of its
// training inputs, and its test statistics [absent, present].
ObserverResult ResultOf(const ObserverSpec& spec, const HotellingTemplate& trained,
                        Eigen::MatrixXd covariance, std::array<int64_t, 2> train,
                        std::array<std::vector<double>, 2> statistics, double confidence);

// The internal noise of the observer at `position` in observer.list on image `key`: its own
// standard normal draw from the image's internal-noise stream (seed, class, index), draw
// number `position`, so that every observer's noise is independent and its own wherever it
// runs. Times the observer's noise standard deviation, it is added to the statistic.
double InternalNoiseDraw(uint64_t seed, const object::ImageKey& key, size_t position);

// One observer, trained: its template by its kind's rule from its features' training moments,
// the pooled covariance and counts of those features, and its internal noise seen through the
// template. What TrainedObservers holds for each observer, and what the Python module trains
// on a user's rows of features.
struct TrainedObserver {
  HotellingTemplate trained;
  Eigen::MatrixXd covariance;
  std::array<int64_t, 2> train{};
  double noise_sd = 0;  // 0 without internal noise
};
// `spec` trained on `absent` and `present` with `settings` (observer.internal_noise for the
// kinds that take it) and the kind's maps.
TrainedObserver TrainObserver(const ObserverSpec& spec, const FeatureMaps& maps,
                              const ObserverSettings& settings, const stats::ClassMoments& absent,
                              const stats::ClassMoments& present);
// Its statistic w^T f of the features of image `key`, plus its internal noise, draw number
// `draw` of the image's stream.
double ScoreObserver(const TrainedObserver& o, const Eigen::VectorXd& features, uint64_t seed,
                     const object::ImageKey& key, size_t draw);

// Sets each result's efficiency against the Hotelling observer of its view among `results`.
void SetEfficiencies(std::vector<ObserverResult>& results);
// Sets each Hotelling-rule result's training diagnostic; images_per_class(train) is the
// study.images_per_class whose split trains on `train` images per class.
void SetTrainingDiagnostics(std::vector<ObserverResult>& results,
                            const std::function<int64_t(int64_t)>& images_per_class);
// The console's and results.json's warning for each observer whose held-out figures training
// error dominates (empty when none).
std::string TrainingWarning(const std::vector<ObserverResult>& results);

// The moments of the rows of `inputs` (one image per row, in index order), grouped and merged
// as the study groups its training images.
stats::ClassMoments GroupedMoments(const Eigen::MatrixXd& inputs);

// Test statistics [observer][class][image].
using Statistics = std::vector<std::array<std::vector<double>, 2>>;

// The templates of a set's observers, trained on `moments`: Errors name the observer whose
// covariance is singular or whose inputs are not finite.
class TrainedObservers {
 public:
  TrainedObservers(const ObserverSet& set, const TrainingMoments& moments);

  // Observer o's test statistic w^T x for the image `key` with these inputs, plus the CHO's
  // internal noise (a normal draw from the image's own stream, so any image can be scored
  // alone).
  double Statistic(size_t o, const ObserverInputs& inputs, const object::ImageKey& key) const;
  // Observer o's statistic of `features` (ObserverSet::Features) of image `key`, its internal
  // noise draw number `draw` of the image's stream: the search task's scanning observers take
  // one draw per location.
  double StatisticOf(size_t o, const Eigen::VectorXd& features, const object::ImageKey& key,
                     size_t draw) const {
    return ScoreObserver(observers_[o], features, set_->seed(), key, draw);
  }
  // Every observer's statistic of one image.
  std::vector<double> Score(const ObserverInputs& inputs, const object::ImageKey& key) const;
  // Each observer's result from its test statistics.
  std::vector<ObserverResult> Results(Statistics statistics) const;

  const HotellingTemplate& Template(size_t o) const { return observers_[o].trained; }

 private:
  const ObserverSet* set_;
  std::vector<TrainedObserver> observers_;
};

}  // namespace stereobs::observer
