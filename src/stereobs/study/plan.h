// How many images a study needs, before it runs (stereobs plan, docs/study.md#planning).
//
// A pilot run of each sweep point measures every observer's SNR; stats/planning.h then gives,
// as functions of study.images_per_class N (split by observer.train_fraction), the width of
// each reported interval and the held-out SNR that training error leaves. For each observer
// the plan is the smallest N for which
//   - the SNR's interval is at most +- snr_within: the ideal SNR's exact interval for
//     Hotelling-rule observers, the held-out SNR's for the others;
//   - the held-out AUC's interval is at most +- auc_within, at the held-out SNR expected at N;
//   - training error leaves at least 95 % of the ideal SNR on new images (Hotelling rule).
//
//   const PlanTargets targets{0.1, 0.02, 0};
//   PointPlan plan = PlanPoint(config.AtPoint(point), targets);
//   std::fputs(FormatPlan(plan, targets).c_str(), stdout);
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "stereobs/core/config.h"
#include "stereobs/core/progress.h"

namespace stereobs::study {

struct PlanTargets {
  double snr_within = 0.1;   // +- on the SNR
  double auc_within = 0.02;  // +- on the AUC
  int64_t pilot = 0;         // the pilot's images per class; 0: DefaultPilotImages
};

struct ObserverPlan {
  std::string name;
  int64_t dimension = 0;
  bool hotelling_rule = true;  // its SNR is the corrected ideal one
  double pilot_snr = 0;        // corrected ideal SNR, or held-out for the others
  double pilot_snr_low = 0, pilot_snr_high = 0;
  double pilot_held_out = 0;
  // At the configuration's own study.images_per_class:
  double expected_held_out = 0, expected_auc = 0;
  double snr_half_width = 0, auc_half_width = 0;
  // study.images_per_class for each target (the largest the search reaches when none does).
  int64_t images_for_snr = 0, images_for_auc = 0, images_for_training = 0;
};

struct PointPlan {
  int64_t pilot_images = 0, configured_images = 0;
  double confidence = 0.95;
  std::vector<ObserverPlan> observers;
};

// A pilot large enough to train every observer: 1.5 times the fewest images per class the
// observers need, and at least 500.
int64_t DefaultPilotImages(const Config& config);

// The plan of one sweep point (config.AtPoint(point)); with `stop`, an Error once it is set.
PointPlan PlanPoint(const Config& config, const PlanTargets& targets,
                    ProgressReporter* progress = nullptr, const std::atomic<bool>* stop = nullptr);

std::string FormatPlan(const PointPlan& plan, const PlanTargets& targets);

}  // namespace stereobs::study
