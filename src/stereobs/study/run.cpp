#include "stereobs/study/run.h"

#include <algorithm>
#include <chrono>
#include <memory>
#include <optional>

#include "stereobs/core/check.h"
#include "stereobs/core/error.h"
#include "stereobs/core/parallel.h"
#include "stereobs/study/checkpoint.h"
#include "stereobs/study/comparisons.h"

namespace stereobs::study {
namespace {

using Clock = std::chrono::steady_clock;

// Test images each rank scores per round: enough to keep its threads busy, few enough that
// progress and checkpoints stay fresh.
constexpr int64_t kTestChunk = 256;

}  // namespace

int64_t GroupsPerRound() { return std::max<int64_t>(8, AllowedThreads()); }

void WriteStatistics(ByteWriter& w, const observer::Statistics& s, int64_t begin, int64_t end) {
  for (const auto& classes : s)
    for (const std::vector<double>& v : classes)
      w.PutArray(v.data() + begin, static_cast<size_t>(end - begin));
}

void ReadStatistics(ByteReader& r, observer::Statistics& s, int64_t begin, int64_t end) {
  for (auto& classes : s)
    for (std::vector<double>& v : classes) {
      const std::vector<double> part = r.GetArray<double>();
      if (static_cast<int64_t>(part.size()) != end - begin)
        r.Fail("statistics of another range of images");
      std::copy(part.begin(), part.end(), v.begin() + begin);
    }
}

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

PointState PointState::Fresh(const StudyPipeline& pipeline) {
  return PointState{pipeline.NewPartial(), 0, pipeline.NewStatistics()};
}

void PointState::Write(ByteWriter& w) const {
  training.Write(w);
  w.Put<int64_t>(tested);
  WriteStatistics(w, statistics, 0, tested);
}

PointState PointState::Read(ByteReader& r, const StudyPipeline& pipeline) {
  PointState s = Fresh(pipeline);
  s.training.Read(r);
  s.tested = r.Get<int64_t>();
  if (s.training.groups > pipeline.TrainingGroups() || s.tested < 0 ||
      s.tested > pipeline.split().test || (s.tested > 0 && !s.trained(pipeline)))
    r.Fail("a state that does not fit this point's images");
  ReadStatistics(r, s.statistics, 0, s.tested);
  return s;
}

bool AdvancePoint(const StudyPipeline& pipeline, Communicator& comm, PointState& state,
                  const PointControl& control) {
  const int rank = comm.rank(), ranks = comm.size();
  // Where rank 0's state stands, at every rank.
  int64_t groups_done = 0, tested = 0;
  {
    ByteWriter w;
    w.Put<int64_t>(state.training.groups);
    w.Put<int64_t>(state.tested);
    const std::string b = comm.Broadcast(rank == 0 ? w.Take() : std::string());
    ByteReader r(b, "the point's state");
    groups_done = r.Get<int64_t>();
    tested = r.Get<int64_t>();
  }
  Clock::time_point saved = Clock::now();
  auto maybe_checkpoint = [&](bool now) {
    if (rank != 0 || !control.checkpoint) return;
    const double since = std::chrono::duration<double>(Clock::now() - saved).count();
    if (!now && since < control.checkpoint_seconds) return;
    control.checkpoint(state);
    saved = Clock::now();
  };
  auto add_others = [&](int64_t round_images, int64_t own) {
    if (rank == 0 && control.progress) control.progress->Add(round_images - own);
  };

  // Training: each round, rank r trains groups [base + r B, base + (r + 1) B); rank 0 folds
  // every rank's groups in index order.
  const int64_t groups = pipeline.TrainingGroups(), per_rank = GroupsPerRound();
  const int64_t train = pipeline.split().train;
  auto group_images = [&](int64_t g0, int64_t g1) {
    return 2 * (std::min(train, g1 * observer::kTrainingGroup) -
                std::min(train, g0 * observer::kTrainingGroup));
  };
  while (groups_done < groups) {
    const int64_t base = groups_done;
    const int64_t round_end = std::min(groups, base + per_rank * ranks);
    const int64_t g0 = std::min(round_end, base + per_rank * rank);
    const int64_t g1 = std::min(round_end, g0 + per_rank);
    std::vector<TrainingPartial> mine;
    if (RunTogether(comm, control.stop, [&] {
          mine = pipeline.TrainGroups(g0, g1, rank == 0 ? control.progress : nullptr, control.stop);
        })) {
      maybe_checkpoint(true);
      return false;
    }
    ByteWriter w;
    for (const TrainingPartial& p : mine) p.Write(w);
    const std::vector<std::string> all = comm.Gather(w.Take());
    if (rank == 0) {
      for (int r = 0; r < ranks; ++r) {
        const int64_t r0 = std::min(round_end, base + per_rank * r);
        const int64_t r1 = std::min(round_end, r0 + per_rank);
        ByteReader in(all[static_cast<size_t>(r)],
                      "the training moments from rank " + std::to_string(r));
        for (int64_t g = r0; g < r1; ++g) {
          TrainingPartial p = pipeline.NewPartial();
          p.Read(in);
          if (p.groups != 1) in.Fail("not one group's moments");
          state.training.Merge(p);
        }
        in.ExpectEnd();
      }
      STEREOBS_CHECK_EQ(state.training.groups, round_end);
    }
    add_others(group_images(base, round_end), group_images(g0, g1));
    groups_done = round_end;
    maybe_checkpoint(false);
  }

  // The templates, from rank 0's fold, at every rank.
  std::unique_ptr<observer::TrainedObservers> trained;
  {
    ByteWriter w;
    if (rank == 0) state.training.moments.Write(w);
    const std::string moments = comm.Broadcast(rank == 0 ? w.Take() : std::string());
    RunTogether(comm, nullptr, [&] {
      TrainingPartial fold = pipeline.NewPartial();
      if (rank == 0) {
        fold.moments = state.training.moments;
      } else {
        ByteReader r(moments, "the training moments from rank 0");
        fold.moments.Read(r);
        r.ExpectEnd();
      }
      fold.groups = groups;
      trained = std::make_unique<observer::TrainedObservers>(pipeline.Train(fold));
    });
  }

  // Testing: each round, rank r scores test images [base + r C, base + (r + 1) C).
  const int64_t n_test = pipeline.split().test;
  observer::Statistics mine = pipeline.NewStatistics();
  while (tested < n_test) {
    const int64_t base = tested;
    const int64_t round_end = std::min(n_test, base + kTestChunk * ranks);
    const int64_t t0 = std::min(round_end, base + kTestChunk * rank);
    const int64_t t1 = std::min(round_end, t0 + kTestChunk);
    if (RunTogether(comm, control.stop, [&] {
          pipeline.Test(*trained, t0, t1, mine, rank == 0 ? control.progress : nullptr,
                        control.stop);
        })) {
      maybe_checkpoint(true);
      return false;
    }
    ByteWriter w;
    WriteStatistics(w, mine, t0, t1);
    const std::vector<std::string> all = comm.Gather(w.Take());
    if (rank == 0) {
      for (int r = 0; r < ranks; ++r) {
        const int64_t r0 = std::min(round_end, base + kTestChunk * r);
        const int64_t r1 = std::min(round_end, r0 + kTestChunk);
        ByteReader in(all[static_cast<size_t>(r)],
                      "the test statistics from rank " + std::to_string(r));
        ReadStatistics(in, state.statistics, r0, r1);
        in.ExpectEnd();
      }
      state.tested = round_end;
    }
    add_others(2 * (round_end - base), 2 * (t1 - t0));
    tested = round_end;
    maybe_checkpoint(false);
  }
  return true;
}

bool RunStudyPoints(const Config& config, StudyResults* results, ProgressReporter* progress,
                    const std::atomic<bool>* stop,
                    const std::function<void(const PointOutcome&)>& on_point,
                    const RunSettings& settings) {
  LocalCommunicator local;
  Communicator& comm = settings.comm ? *settings.comm : local;
  const bool root = comm.rank() == 0;
  STEREOBS_CHECK(!root || results);
  const std::vector<SweepPoint> points = config.SweepPoints();
  for (size_t k = 0; k < points.size(); ++k) {
    const auto point_start = Clock::now();
    PointOutcome outcome;
    outcome.index = k;
    outcome.point = &points[k];
    auto fail = [&](const std::string& error) {
      if (!root) return;
      results->AddFailure(k, points[k], error);
      outcome.failed = true;
      outcome.error = error;
      if (on_point) on_point(outcome);
    };
    std::unique_ptr<StudyPipeline> pipeline;
    std::optional<PointState> state;
    double seconds_before = 0;  // spent on this point before a resumed run
    bool finished = false;
    try {
      if (RunTogether(comm, stop, [&] {
            pipeline = std::make_unique<StudyPipeline>(config.AtPoint(points[k]));
            state = PointState::Fresh(*pipeline);
            if (root && settings.checkpoints)
              if (auto saved = settings.checkpoints->Load(k, *pipeline)) {
                state = std::move(saved->state);
                seconds_before = saved->seconds;
                finished = state->done(*pipeline);
              }
          }))
        return false;
      if (finished && progress) progress->Add(pipeline->ImagesPerRun());
      PointControl control{progress, stop, {}, settings.checkpoint_seconds};
      if (settings.checkpoints)
        control.checkpoint = [&](const PointState& s) {
          settings.checkpoints->Save(
              k, s,
              seconds_before + std::chrono::duration<double>(Clock::now() - point_start).count());
        };
      if (!AdvancePoint(*pipeline, comm, *state, control)) return false;
    } catch (const CollectiveError& e) {
      fail(e.what());
      continue;
    }
    if (!root) continue;
    // Rank 0 alone: the result, its files, and the checkpoint of the finished point.
    StudyResult result;
    ExamplePair example;
    try {
      const observer::TrainedObservers trained = pipeline->Train(state->training);
      const double seconds =
          seconds_before + std::chrono::duration<double>(Clock::now() - point_start).count();
      if (settings.checkpoints && !finished) settings.checkpoints->Save(k, *state, seconds);
      result = pipeline->Finish(state->training, trained, std::move(state->statistics));
      CheckFinite(result);
      // An example stereo pair as displayed: image 0 of the signal-present class, full frame.
      example = pipeline->Example({object::Hypothesis::kPresent, 0});
    } catch (const Error& e) {
      fail(e.what());
      continue;
    }
    const double seconds =
        seconds_before + std::chrono::duration<double>(Clock::now() - point_start).count();
    const size_t first = results->AddPoint(k, points[k], result, example, seconds);
    outcome.table = FormatPointTable(points[k], result);
    outcome.warning = ClipWarning(points[k], result);
    outcome.comparisons = results->comparisons().Format(first);
    outcome.resumed = finished;
    if (on_point) on_point(outcome);
  }
  // The last word on a stop: a signal after the last point still marks the run stopped.
  return !RunTogether(comm, stop, [] {});
}

}  // namespace stereobs::study
