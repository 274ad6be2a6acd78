#include "stereobs/observer/training.h"

#include <cmath>
#include <cstdio>
#include <string>

#include "stereobs/core/check.h"
#include "stereobs/core/random.h"
#include "stereobs/stats/planning.h"

namespace stereobs::observer {

TrainingMoments::TrainingMoments(const ObserverSet& set) : set_(&set) {
  for (size_t o = 0; o < set.size(); ++o)
    moments_.push_back(
        {stats::ClassMoments(set.Dimension(o)), stats::ClassMoments(set.Dimension(o))});
}

void TrainingMoments::Add(object::Hypothesis h, const ObserverInputs& inputs) {
  for (size_t o = 0; o < moments_.size(); ++o)
    moments_[o][static_cast<size_t>(h)].Add(set_->Features(o, inputs));
}

void TrainingMoments::Merge(const TrainingMoments& other) {
  STEREOBS_CHECK_EQ(moments_.size(), other.moments_.size());
  for (size_t o = 0; o < moments_.size(); ++o)
    for (size_t h = 0; h < 2; ++h) moments_[o][h].Merge(other.moments_[o][h]);
}

void TrainingMoments::Write(ByteWriter& w) const {
  w.Put<uint64_t>(moments_.size());
  for (const auto& pair : moments_)
    for (const stats::ClassMoments& m : pair) m.Write(w);
}

void TrainingMoments::Read(ByteReader& r) {
  if (r.Get<uint64_t>() != moments_.size()) r.Fail("moments of another list of observers");
  for (size_t o = 0; o < moments_.size(); ++o)
    for (auto& m : moments_[o]) m.Read(r);
}

TrainingMoments AccumulateTraining(
    const ObserverSet& set, int64_t train,
    const std::function<ObserverInputs(const object::ImageKey&)>& inputs) {
  TrainingMoments total(set);
  for (int64_t begin = 0; begin < train; begin += kTrainingGroup) {
    TrainingMoments group(set);
    for (int64_t i = begin; i < std::min(train, begin + kTrainingGroup); ++i)
      for (object::Hypothesis h : {object::Hypothesis::kAbsent, object::Hypothesis::kPresent})
        group.Add(h, inputs({h, static_cast<uint32_t>(i)}));
    total.Merge(group);
  }
  return total;
}

TrainedObserver TrainObserver(const ObserverSpec& spec, const FeatureMaps& maps,
                              const ObserverSettings& settings, const stats::ClassMoments& absent,
                              const stats::ClassMoments& present) {
  const double internal = spec.kind->internal_noise() ? settings.internal_noise : 0.0;
  TrainedObserver t;
  t.trained = spec.kind->Train(absent, present, spec.name, maps, settings, internal);
  t.covariance = stats::PooledCovariance(absent, present);
  t.train = {absent.count(), present.count()};
  if (internal > 0) {
    // The internal noise n ~ N(0, internal diag K) seen through the template.
    const Eigen::VectorXd k = t.covariance.diagonal();
    t.noise_sd = std::sqrt(internal * t.trained.w.cwiseAbs2().dot(k));
  }
  return t;
}

double ScoreObserver(const TrainedObserver& o, const Eigen::VectorXd& features, uint64_t seed,
                     const object::ImageKey& key, size_t draw) {
  double value = o.trained.w.dot(features);
  if (o.noise_sd > 0) value += o.noise_sd * InternalNoiseDraw(seed, key, draw);
  return value;
}

TrainedObservers::TrainedObservers(const ObserverSet& set, const TrainingMoments& moments)
    : set_(&set) {
  constexpr auto kAbsent = object::Hypothesis::kAbsent, kPresent = object::Hypothesis::kPresent;
  for (size_t o = 0; o < set.size(); ++o)
    observers_.push_back(TrainObserver(set.spec(o), set.maps(), set.settings(),
                                       moments.Of(o, kAbsent), moments.Of(o, kPresent)));
}

double TrainedObservers::Statistic(size_t o, const ObserverInputs& inputs,
                                   const object::ImageKey& key) const {
  // The internal noise is draw o of the image's stream: o is the observer's place in the list.
  return ScoreObserver(observers_[o], set_->Features(o, inputs), set_->seed(), key, o);
}

double InternalNoiseDraw(uint64_t seed, const object::ImageKey& key, size_t position) {
  const RandomStream noise{seed, Stream::kInternalNoise, static_cast<uint32_t>(key.hypothesis),
                           key.index};
  return noise.NormalAt(position);
}

std::vector<double> TrainedObservers::Score(const ObserverInputs& inputs,
                                            const object::ImageKey& key) const {
  std::vector<double> values(set_->size());
  for (size_t o = 0; o < values.size(); ++o) values[o] = Statistic(o, inputs, key);
  return values;
}

ObserverResult ResultOf(const ObserverSpec& spec, const HotellingTemplate& trained,
                        Eigen::MatrixXd covariance, std::array<int64_t, 2> train,
                        std::array<std::vector<double>, 2> statistics, double confidence) {
  ObserverResult r;
  r.spec = spec;
  r.dimension = trained.w.size();
  r.train = train;
  r.test = {static_cast<int64_t>(statistics[0].size()), static_cast<int64_t>(statistics[1].size())};
  r.auc = stats::EstimateAuc(statistics[1], statistics[0], confidence);
  r.statistic_snr = stats::StatisticSnr(statistics[1], statistics[0]);
  r.auc_from_snr = stats::AucFromSnr(r.statistic_snr);
  r.held_out = stats::HeldOutSnr({&statistics[1], &statistics[0]}, confidence);
  if (spec.kind->rule() == Rule::kHotelling) {
    r.snr =
        stats::EstimateHotellingSnr(trained.d2, r.train[0], r.train[1], r.dimension, confidence);
  } else {
    // No correction of the plug-in is known for these rules: the SNR of the trained template
    // on the held-out images is the estimate, with its interval.
    r.snr_correction = SnrCorrection::kHeldOut;
    r.snr.d2 = trained.d2;
    r.snr.snr = std::sqrt(trained.d2);
    r.snr.snr_corrected = r.held_out.estimate;
    r.snr.snr2_corrected = r.held_out.estimate * std::abs(r.held_out.estimate);
    r.snr.ci_low = r.held_out.ci_low;
    r.snr.ci_high = r.held_out.ci_high;
    r.snr.confidence = confidence;
  }
  r.statistics = std::move(statistics);
  r.covariance = std::move(covariance);
  r.template_w = trained.w;
  return r;
}

void SetEfficiencies(std::vector<ObserverResult>& results) {
  for (ObserverResult& r : results) {
    r.efficiency_ideal.reset();
    r.efficiency_held_out.reset();
    auto squared = [](double a, double b) { return (a / b) * std::abs(a / b); };
    for (const ObserverResult& ideal : results) {
      if (!ideal.spec.kind->ideal() || ideal.spec.view != r.spec.view) continue;
      if (r.snr_correction == SnrCorrection::kHotelling && ideal.snr.snr_corrected > 0)
        r.efficiency_ideal = squared(r.snr.snr_corrected, ideal.snr.snr_corrected);
      if (ideal.held_out.estimate > 0)
        r.efficiency_held_out = squared(r.held_out.estimate, ideal.held_out.estimate);
    }
  }
}

void SetTrainingDiagnostics(std::vector<ObserverResult>& results,
                            const std::function<int64_t(int64_t)>& images_per_class) {
  for (ObserverResult& r : results) {
    r.training.reset();
    if (r.snr_correction != SnrCorrection::kHotelling || !(r.snr.snr_corrected > 0)) continue;
    TrainingDiagnostic t;
    t.dimension = r.dimension;
    t.train = r.train;
    t.predicted_ratio =
        stats::HeldOutSnrRatio(r.dimension, r.train[0], r.train[1], r.snr.snr_corrected);
    t.observed_ratio = r.held_out.estimate / r.snr.snr_corrected;
    t.dominated = t.predicted_ratio < TrainingDiagnostic::kWithin;
    t.train_for_within = stats::TrainingImagesForRatio(r.dimension, r.snr.snr_corrected,
                                                       TrainingDiagnostic::kWithin);
    t.images_per_class_for_within = images_per_class(t.train_for_within);
    r.training = t;
  }
}

std::string TrainingWarning(const std::vector<ObserverResult>& results) {
  std::string list;
  for (const ObserverResult& r : results) {
    if (!r.training || !r.training->dominated) continue;
    const TrainingDiagnostic& t = *r.training;
    char line[320];
    std::snprintf(line, sizeof line,
                  "%s (%lld dimensions, %lld + %lld training images: an expected %.0f %% of its "
                  "ideal SNR %.3f, %.0f %% measured; study.images_per_class = %lld for %.0f %%)",
                  r.spec.name.c_str(), static_cast<long long>(t.dimension),
                  static_cast<long long>(t.train[0]), static_cast<long long>(t.train[1]),
                  100 * t.predicted_ratio, r.snr.snr_corrected, 100 * t.observed_ratio,
                  static_cast<long long>(t.images_per_class_for_within),
                  100 * TrainingDiagnostic::kWithin);
    list += (list.empty() ? "" : ", ") + std::string(line);
  }
  if (list.empty()) return "";
  return "training error holds the held-out SNR and AUC below the ideal SNR of " + list +
         " (docs/observers.md#training-error-diagnostics)";
}

stats::ClassMoments GroupedMoments(const Eigen::MatrixXd& inputs) {
  const int64_t n = inputs.rows();
  stats::ClassMoments total(inputs.cols());
  for (int64_t begin = 0; begin < n; begin += kTrainingGroup) {
    stats::ClassMoments group(inputs.cols());
    for (int64_t i = begin; i < std::min(n, begin + kTrainingGroup); ++i)
      group.Add(Eigen::VectorXd(inputs.row(i).transpose()));
    total.Merge(group);
  }
  return total;
}

std::vector<ObserverResult> TrainedObservers::Results(Statistics statistics) const {
  STEREOBS_CHECK_EQ(statistics.size(), set_->size());
  std::vector<ObserverResult> results;
  for (size_t o = 0; o < set_->size(); ++o) {
    const TrainedObserver& t = observers_[o];
    results.push_back(ResultOf(set_->spec(o), t.trained, t.covariance, t.train,
                               std::move(statistics[o]), set_->settings().confidence));
    results.back().input_template = set_->InputTemplate(o, t.trained.w);
    for (const Eigen::MatrixXd* profiles : set_->ChannelProfiles(o))
      results.back().channels.push_back(*profiles);
  }
  SetEfficiencies(results);
  return results;
}

}  // namespace stereobs::observer
