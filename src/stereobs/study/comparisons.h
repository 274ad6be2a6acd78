// Paired comparisons of a study (stats/comparison.h), computed as its points finish:
//
// - between each sweep point and the reference point (the first, or compare.reference), for
//   each observer: the difference of the AUCs (DeLong, paired) and of the held-out SNRs
//   (bootstrap over image indices), paired when the swept keys that differ keep the test images
//   the same (camera, render, transfer, display, observer settings), independent otherwise;
// - between observers within a point, on the same images: stereo against left and against
//   right (AUC and SNR differences, and the stereo gain SNR_stereo / SNR_eye), and each observer
//   against hotelling:volume (its efficiency (SNR / SNR_volume)^2);
// - Holm-adjusted p-values over the study's hypotheses, each counted once: the AUC difference
//   and the SNR difference of each comparison (the SNR ratio tests the same hypothesis as the
//   difference, so it shares its adjusted p-value), leaving out comparisons whose two sides have
//   the same test statistics (a volume observer across display settings: no hypothesis, p = 1).
//
//   StudyComparisons comparisons(config);
//   comparisons.AddPoint(k, point, result);      // as each point finishes
//   nlohmann::json j = comparisons.ToJson();
#pragma once

#include <nlohmann/json.hpp>

#include <array>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "stereobs/core/config.h"
#include "stereobs/stats/comparison.h"
#include "stereobs/study/pipeline.h"
#include "stereobs/study/record.h"

namespace stereobs::study {

void AddCompareKeys(Schema& schema);

// Whether two points that differ in `key` still test the same images (the same volumes with
// the same indices): true for the camera, renderer, transfer function, display and observer
// settings, false for what changes the volumes or which images are tested.
bool KeepsImagesPaired(const std::string& key);

struct Comparison {
  enum class Kind { kPoints, kObservers } kind = Kind::kPoints;
  size_t point = 0, other_point = 0;     // kPoints: point against other_point (the reference)
  std::string observer, other_observer;  // kObservers: observer against other_observer
  std::string unpaired_because;          // the differing key that changes the images
  // Both sides have the same test statistics, bit for bit (a volume observer between points that
  // differ only after the volume): the difference is zero by construction, not a test.
  bool identical = false;
  std::optional<stats::Difference> auc, snr, gain, efficiency;
};

class StudyComparisons final : public TaskComparisons {
 public:
  explicit StudyComparisons(const Config& config);

  // A detection point's record (study/detection.h).
  size_t AddPoint(size_t index, const SweepPoint& point, const PointRecord& record) override;

  // Compares the point with the reference (or keeps it until the reference finishes) and its
  // observers with each other; returns the position of its first new comparison.
  size_t AddPoint(size_t index, const SweepPoint& point, const StudyResult& result);

  // The most memory the resamples take: two sets of indices for every test image.
  static uint64_t MemoryNeeded(const Config& config);

  size_t reference() const { return reference_; }
  const std::vector<Comparison>& comparisons() const { return comparisons_; }
  // Holm-adjusted p-values of each comparison, in the order of comparisons(): the family is the
  // AUC and SNR differences of every comparison that is not `identical` (those get 1); the SNR
  // ratio shares the SNR difference's value. `family` is the number of hypotheses.
  struct Adjusted {
    double auc = 1, snr = 1;
  };
  std::vector<Adjusted> AdjustedPValues(size_t* family = nullptr) const;

  nlohmann::json ToJson() const override;
  std::string ToCsv() const override;
  // The console lines of comparisons()[first...].
  std::string Format(size_t first) const override;

 private:
  struct Finished {
    SweepPoint point;
    // observer name and its test statistics [absent, present], in observer.list's order
    std::vector<std::pair<std::string, std::array<std::vector<double>, 2>>> statistics;
    // each observer's held-out SNR on the study's shared resamples
    std::vector<std::vector<double>> bootstrap;
  };
  void CompareWithReference(size_t index, const Finished& point);
  // The study's resamples for n1 present and n0 absent test images: set 0 is shared by every
  // paired comparison, set 1 (drawn independently) serves the unpaired side.
  const stats::Resamples& ResamplesFor(size_t n1, size_t n0, int set);

  std::vector<SweepPoint> points_;
  size_t reference_ = 0;
  double confidence_;
  int resamples_;
  uint64_t seed_;
  std::optional<Finished> reference_point_;
  std::map<size_t, Finished> waiting_;  // finished before the reference
  std::vector<Comparison> comparisons_;
  std::map<std::array<size_t, 3>, stats::Resamples> resamples_cache_;
};

}  // namespace stereobs::study
