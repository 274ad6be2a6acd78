#include "stereobs/study/task.h"

#include "stereobs/study/detection.h"
#include "stereobs/study/estimation.h"
#include "stereobs/study/search.h"

namespace stereobs::study {

void TaskPartial::Write(ByteWriter& w) const {
  w.Put<uint64_t>(phase);
  w.Put<int64_t>(done);
  WriteBody(w);
}

void TaskPartial::Read(ByteReader& r, const TaskPlan& plan) {
  phase = r.Get<uint64_t>();
  done = r.Get<int64_t>();
  if (phase > plan.phases.size() || done < 0 ||
      (phase < plan.phases.size() && done > plan.phases[phase].units()) ||
      (phase == plan.phases.size() && done != 0))
    r.Fail("a state that does not fit this point's work");
  ReadBody(r);
}

int64_t TaskPartial::Images(const TaskPlan& plan) const {
  int64_t n = 0;
  for (size_t p = 0; p < phase && p < plan.phases.size(); ++p)
    n += plan.phases[p].Images(0, plan.phases[p].units());
  if (phase < plan.phases.size()) n += plan.phases[phase].Images(0, done);
  return n;
}

const Task& TaskOf(const Config& config) {
  // Each task registers here: its name is a value of study.task.
  if (IsEstimation(config)) return EstimationTask();
  if (IsSearch(config)) return SearchTask();
  return DetectionTask();
}

}  // namespace stereobs::study
