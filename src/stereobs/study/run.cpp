#include "stereobs/study/run.h"

#include <chrono>

#include "stereobs/core/error.h"
#include "stereobs/study/comparisons.h"
#include "stereobs/study/pipeline.h"

namespace stereobs::study {

int64_t CheckStudy(const Config& config, int threads) {
  int64_t images = 0;
  for (const SweepPoint& p : config.SweepPoints()) {
    const Config c = config.AtPoint(p);
    const StudyPipeline check(c);
    check.CheckMemory(threads, StudyComparisons::MemoryNeeded(c));
    images += check.ImagesPerRun();
  }
  return images;
}

bool RunStudyPoints(const Config& config, StudyResults& results, ProgressReporter* progress,
                    const std::atomic<bool>* stop,
                    const std::function<void(const PointOutcome&)>& on_point) {
  const std::vector<SweepPoint> points = config.SweepPoints();
  auto stopped = [&] { return stop && stop->load(); };
  for (size_t k = 0; k < points.size(); ++k) {
    if (stopped()) return false;
    const auto point_start = std::chrono::steady_clock::now();
    PointOutcome outcome;
    outcome.index = k;
    outcome.point = &points[k];
    StudyResult result;
    ExamplePair example;
    try {
      const StudyPipeline pipeline(config.AtPoint(points[k]));
      result = pipeline.Run(progress, stop);
      if (!result.complete) return false;
      CheckFinite(result);
      // An example stereo pair as displayed: image 0 of the signal-present class, full frame.
      example = pipeline.Example({object::Hypothesis::kPresent, 0});
    } catch (const Error& e) {
      results.AddFailure(k, points[k], e.what());
      outcome.failed = true;
      outcome.error = e.what();
      if (on_point) on_point(outcome);
      continue;
    }
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - point_start).count();
    const size_t first = results.AddPoint(k, points[k], result, example, seconds);
    outcome.table = FormatPointTable(points[k], result);
    outcome.warning = ClipWarning(points[k], result);
    outcome.comparisons = results.comparisons().Format(first);
    if (on_point) on_point(outcome);
  }
  return !stopped();
}

}  // namespace stereobs::study
