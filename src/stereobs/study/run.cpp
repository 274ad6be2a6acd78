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

std::unique_ptr<observer::TrainedObservers> AdvancePoint(const StudyPipeline& pipeline,
                                                         Communicator& comm, PointState& state,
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
    r.ExpectEnd();
  }
  Clock::time_point saved = Clock::now();
  auto maybe_checkpoint = [&](bool now) {
    if (rank != 0 || !control.checkpoint) return;
    const double since = std::chrono::duration<double>(Clock::now() - saved).count();
    if (!now && since < control.checkpoint_seconds) return;
    control.checkpoint(state);
    saved = Clock::now();
  };

  // Training: each round takes the next L groups, dealt round-robin: rank r trains groups
  // base + r, base + r + ranks, ... Slot k of the round is then groups base + k ranks ..
  // base + (k + 1) ranks - 1, one per rank in rank order: gathered slot by slot, they reach
  // rank 0 in index order, to be folded one group at a time (one group's moments per message,
  // in buffers kept from slot to slot).
  const int64_t groups = pipeline.TrainingGroups(), per_rank = GroupsPerRound();
  // A resumed point's work already done counts as done.
  if (rank == 0 && control.progress)
    control.progress->Add(pipeline.GroupImages(0, groups_done) + 2 * tested);
  std::string outgoing;
  std::vector<std::string> incoming;
  TrainingPartial scratch = pipeline.NewPartial();
  while (groups_done < groups) {
    const int64_t base = groups_done;
    const int64_t round_end = std::min(groups, base + per_rank * ranks);
    std::vector<int64_t> own;
    for (int64_t g = base + rank; g < round_end; g += ranks) own.push_back(g);
    std::vector<TrainingPartial> mine;
    if (RunTogether(comm, control.stop, [&] {
          mine = pipeline.TrainGroups(own, rank == 0 ? control.progress : nullptr, control.stop);
        })) {
      maybe_checkpoint(true);
      return nullptr;
    }
    int64_t others = 0;
    for (int64_t slot = base; slot < round_end; slot += ranks) {
      const size_t k = static_cast<size_t>((slot - base) / ranks);
      if (rank == 0) state.training.Merge(mine[k]);
      if (ranks == 1) continue;
      ByteWriter w(std::move(outgoing));
      if (rank != 0 && k < mine.size()) mine[k].Write(w);
      outgoing = w.Take();
      comm.GatherInto(outgoing, incoming);
      if (rank != 0) continue;
      for (int r = 1; r < ranks && slot + r < round_end; ++r) {
        ByteReader in(incoming[static_cast<size_t>(r)],
                      "the training moments from rank " + std::to_string(r));
        scratch.Read(in);
        in.ExpectEnd();
        if (scratch.groups != 1) in.Fail("not one group's moments");
        state.training.Merge(scratch);
        others += pipeline.GroupImages(slot + r, slot + r + 1);
      }
    }
    if (rank == 0) {
      STEREOBS_CHECK_EQ(state.training.groups, round_end);
      if (control.progress) control.progress->Add(others);
    }
    groups_done = round_end;
    maybe_checkpoint(false);
  }

  // The templates, from rank 0's fold, at every rank.
  std::unique_ptr<observer::TrainedObservers> trained;
  {
    std::string moments;
    if (rank == 0 && ranks > 1) {
      ByteWriter w;
      state.training.moments.Write(w);
      moments = w.Take();
    }
    if (ranks > 1) comm.BroadcastInPlace(moments);
    RunTogether(comm, nullptr, [&] {
      if (rank == 0) {
        trained = std::make_unique<observer::TrainedObservers>(pipeline.Train(state.training));
        return;
      }
      TrainingPartial fold = pipeline.NewPartial();
      ByteReader r(moments, "the training moments from rank 0");
      fold.moments.Read(r);
      r.ExpectEnd();
      fold.groups = groups;
      trained = std::make_unique<observer::TrainedObservers>(pipeline.Train(fold));
    });
  }

  // Testing: each round takes the next L test images and gives rank r the r-th of L / ranks
  // consecutive ones; rank 0's go straight into its state.
  const int64_t n_test = pipeline.split().test;
  observer::Statistics mine = rank == 0 ? observer::Statistics{} : pipeline.NewStatistics();
  observer::Statistics& slots = rank == 0 ? state.statistics : mine;
  auto share = [&](int64_t base, int64_t length, int r) {
    return std::pair<int64_t, int64_t>{base + length * r / ranks, base + length * (r + 1) / ranks};
  };
  while (tested < n_test) {
    const int64_t base = tested;
    const int64_t length = std::min(n_test - base, kTestChunk * ranks);
    const auto [t0, t1] = share(base, length, rank);
    if (RunTogether(comm, control.stop, [&] {
          pipeline.Test(*trained, t0, t1, slots, rank == 0 ? control.progress : nullptr,
                        control.stop);
        })) {
      maybe_checkpoint(true);
      return nullptr;
    }
    if (ranks > 1) {
      ByteWriter w(std::move(outgoing));
      if (rank != 0) WriteStatistics(w, mine, t0, t1);
      outgoing = w.Take();
      comm.GatherInto(outgoing, incoming);
    }
    if (rank == 0) {
      for (int r = 1; r < ranks; ++r) {
        const auto [r0, r1] = share(base, length, r);
        ByteReader in(incoming[static_cast<size_t>(r)],
                      "the test statistics from rank " + std::to_string(r));
        ReadStatistics(in, state.statistics, r0, r1);
        in.ExpectEnd();
      }
      state.tested = base + length;
      if (control.progress) control.progress->Add(2 * (length - (t1 - t0)));
    }
    tested = base + length;
    maybe_checkpoint(false);
  }
  return trained;
}

PointOutcome RecordFailure(size_t k, const SweepPoint& point, const std::string& error,
                           StudyResults& results) {
  results.AddFailure(k, point, error);
  PointOutcome outcome;
  outcome.index = k;
  outcome.point = &point;
  outcome.failed = true;
  outcome.error = error;
  return outcome;
}

PointOutcome RecordPoint(const StudyPipeline& pipeline, const observer::TrainedObservers& trained,
                         const TrainingPartial& training, observer::Statistics statistics, size_t k,
                         const SweepPoint& point, StudyResults& results, double seconds) {
  StudyResult result;
  ExamplePair example;
  try {
    result = pipeline.Finish(training, trained, std::move(statistics));
    CheckFinite(result);
    // An example stereo pair as displayed: image 0 of the signal-present class, full frame.
    example = pipeline.Example({object::Hypothesis::kPresent, 0});
  } catch (const Error& e) {
    return RecordFailure(k, point, e.what(), results);
  }
  const size_t first = results.AddPoint(k, point, result, example, seconds);
  PointOutcome outcome;
  outcome.index = k;
  outcome.point = &point;
  outcome.table = FormatPointTable(point, result);
  outcome.warning = PointWarning(point, result);
  outcome.comparisons = results.comparisons().Format(first);
  return outcome;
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
    auto fail = [&](const std::string& error) {
      if (!root) return;
      const PointOutcome outcome = RecordFailure(k, points[k], error, *results);
      if (on_point) on_point(outcome);
    };
    std::unique_ptr<StudyPipeline> pipeline;
    std::optional<PointState> state;
    std::unique_ptr<observer::TrainedObservers> trained;
    double seconds_before = 0;  // spent on this point before a resumed run
    const auto elapsed = [&] {
      return seconds_before + std::chrono::duration<double>(Clock::now() - point_start).count();
    };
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
      PointControl control{progress, stop, {}, settings.checkpoint_seconds};
      if (settings.checkpoints)
        control.checkpoint = [&](const PointState& s) {
          settings.checkpoints->Save(k, s, elapsed());
        };
      trained = AdvancePoint(*pipeline, comm, *state, control);
      if (!trained) return false;
    } catch (const CollectiveError& e) {
      fail(e.what());
      continue;
    }
    if (!root) continue;
    // Rank 0 alone: the checkpoint of the finished point, then its result and files.
    try {
      if (settings.checkpoints && !finished) settings.checkpoints->Save(k, *state, elapsed());
    } catch (const Error& e) {
      fail(e.what());
      continue;
    }
    const PointOutcome recorded =
        RecordPoint(*pipeline, *trained, state->training, std::move(state->statistics), k,
                    points[k], *results, elapsed());
    if (on_point) on_point(recorded);
  }
  // The last word on a stop: a signal after the last point still marks the run stopped.
  return !RunTogether(comm, stop, [] {});
}

}  // namespace stereobs::study
