#include "stereobs/study/plan.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "stereobs/core/error.h"
#include "stereobs/observer/observer_config.h"
#include "stereobs/stats/planning.h"
#include "stereobs/stats/snr.h"
#include "stereobs/study/pipeline.h"
#include "stereobs/study/study_config.h"

namespace stereobs::study {
namespace {

constexpr int64_t kMostImages = 100000000;  // study.images_per_class's own limit

}  // namespace

int64_t DefaultPilotImages(const Config& c) {
  const observer::ObserverSet set =
      observer::CreateObserverSet(c, static_cast<uint64_t>(c.GetInt("study.seed")));
  const observer::ObserverSettings& s = set.settings();
  int64_t per_class = 2;
  for (size_t o = 0; o < set.size(); ++o)
    if (const Eigen::Index p = set.InvertedDimension(o); p > 0)
      per_class = std::max(per_class, (stats::MinimumTrainingImages(p) + 1) / 2);
  const int64_t needed = stats::SmallestCount(4, kMostImages, [&](int64_t n) {
    const observer::ImageSplit k = observer::SplitCounts(s, n);
    return k.train >= per_class && k.test >= 2;
  });
  return std::max<int64_t>(500, (3 * needed + 1) / 2);
}

PointPlan PlanPoint(const Config& config, const PlanTargets& targets, ProgressReporter* progress,
                    const std::atomic<bool>* stop) {
  PointPlan plan;
  plan.configured_images = config.GetInt("study.images_per_class");
  plan.pilot_images = targets.pilot > 0 ? targets.pilot : DefaultPilotImages(config);
  Config pilot = config;
  pilot.Set("study.images_per_class=" + std::to_string(plan.pilot_images));
  const StudyPipeline pipeline(pilot);
  const StudyResult result = pipeline.Run(progress, stop);
  if (!result.complete) throw Error("the plan's pilot was stopped");
  const observer::ObserverSettings& s = pipeline.observers().settings();
  plan.confidence = s.confidence;
  for (const observer::ObserverResult& r : result.observers) {
    ObserverPlan o;
    o.name = r.spec.name;
    o.dimension = r.dimension;
    o.hotelling_rule = r.snr_correction == observer::SnrCorrection::kHotelling;
    o.pilot_snr = r.snr.snr_corrected;
    o.pilot_snr_low = r.snr.ci_low;
    o.pilot_snr_high = r.snr.ci_high;
    o.pilot_held_out = r.held_out.estimate;
    const int64_t p = r.dimension;
    const double snr = std::max(o.pilot_snr, 1e-6);
    // The held-out SNR at N images per class: the ideal one less training error, or (for an
    // observer without an ideal SNR) the pilot's held-out SNR.
    auto held_out = [&](int64_t n) {
      const observer::ImageSplit k = observer::SplitCounts(s, n);
      if (!o.hotelling_rule) return o.pilot_held_out;
      return snr * stats::HeldOutSnrRatio(p, k.train, k.train, snr);
    };
    auto snr_width = [&](int64_t n) {
      const observer::ImageSplit k = observer::SplitCounts(s, n);
      return o.hotelling_rule ? stats::IdealSnrHalfWidth(snr, p, k.train, s.confidence)
                              : stats::HeldOutSnrHalfWidth(held_out(n), k.test, s.confidence);
    };
    auto auc_width = [&](int64_t n) {
      return stats::AucHalfWidth(stats::AucFromSnr(std::max(0.0, held_out(n))),
                                 observer::SplitCounts(s, n).test, s.confidence);
    };
    const int64_t n = plan.configured_images;
    o.expected_held_out = held_out(n);
    o.expected_auc = stats::AucFromSnr(std::max(0.0, o.expected_held_out));
    o.snr_half_width = snr_width(n);
    o.auc_half_width = auc_width(n);
    o.images_for_snr = stats::SmallestCount(
        4, kMostImages, [&](int64_t m) { return snr_width(m) <= targets.snr_within; });
    o.images_for_auc = stats::SmallestCount(
        4, kMostImages, [&](int64_t m) { return auc_width(m) <= targets.auc_within; });
    if (o.hotelling_rule && !s.resubstitution)
      o.images_for_training = stats::SmallestCount(4, kMostImages, [&](int64_t m) {
        const observer::ImageSplit k = observer::SplitCounts(s, m);
        return stats::HeldOutSnrRatio(p, k.train, k.train, snr) >=
               observer::TrainingDiagnostic::kWithin;
      });
    plan.observers.push_back(std::move(o));
  }
  return plan;
}

std::string FormatPlan(const PointPlan& plan, const PlanTargets& targets) {
  std::string out;
  char line[512];
  std::snprintf(line, sizeof line,
                "pilot of %lld images per class; at the configured %lld (study.images_per_class) "
                "each observer expects the SNR +- and the AUC +- below; N: the images per class "
                "for SNR +- %.3g, AUC +- %.3g, and a held-out SNR within 5 %% of the ideal (%.0f "
                "%% intervals)\n%-18s %5s  %-24s %-15s %-9s %-15s %10s %10s %10s\n",
                static_cast<long long>(plan.pilot_images),
                static_cast<long long>(plan.configured_images), targets.snr_within,
                targets.auc_within, 100 * plan.confidence, "observer", "dim", "pilot SNR", "SNR +-",
                "held-out", "AUC +-", "N for SNR", "N for AUC", "N for 95 %");
  out += line;
  for (const ObserverPlan& o : plan.observers) {
    char pilot[64], snr[40], held[24], auc[40], training[24] = "-";
    std::snprintf(pilot, sizeof pilot, "%.3f [%.3f, %.3f]", o.pilot_snr, o.pilot_snr_low,
                  o.pilot_snr_high);
    // The SNR the study would report: ideal (corrected) for the Hotelling rule, else held-out.
    std::snprintf(snr, sizeof snr, "%.3f +- %.3f",
                  o.hotelling_rule ? o.pilot_snr : o.expected_held_out, o.snr_half_width);
    std::snprintf(held, sizeof held, "%.3f", o.expected_held_out);
    std::snprintf(auc, sizeof auc, "%.3f +- %.3f", o.expected_auc, o.auc_half_width);
    if (o.images_for_training > 0)
      std::snprintf(training, sizeof training, "%lld",
                    static_cast<long long>(o.images_for_training));
    std::snprintf(line, sizeof line, "%-18s %5lld  %-24s %-15s %-9s %-15s %10lld %10lld %10s\n",
                  o.name.c_str(), static_cast<long long>(o.dimension), pilot, snr, held, auc,
                  static_cast<long long>(o.images_for_snr),
                  static_cast<long long>(o.images_for_auc), training);
    out += line;
  }
  return out;
}

}  // namespace stereobs::study
