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
#include "stereobs/study/record.h"

namespace stereobs::study {
namespace {

using Clock = std::chrono::steady_clock;

// The units rank `rank` runs of the round [base, end): base + rank, base + rank + ranks, ...
std::vector<int64_t> OwnUnits(int64_t base, int64_t end, int rank, int ranks) {
  std::vector<int64_t> own;
  for (int64_t u = base + rank; u < end; u += ranks) own.push_back(u);
  return own;
}

}  // namespace

int64_t GroupsPerRound() { return std::max<int64_t>(8, AllowedThreads()); }

int64_t StudyImages(const Config& config) {
  const Task& task = TaskOf(config);
  int64_t images = 0;
  for (const SweepPoint& p : config.SweepPoints()) images += task.Plan(config.AtPoint(p)).Images();
  return images;
}

int64_t CheckStudy(const Config& config, int threads) {
  const Task& task = TaskOf(config);
  const uint64_t comparisons = StudyComparisons::MemoryNeeded(config);
  int64_t images = 0;
  for (const SweepPoint& p : config.SweepPoints()) {
    const Config c = config.AtPoint(p);
    task.Build(c)->CheckMemory(threads, comparisons);
    images += task.Plan(c).Images();
  }
  return images;
}

bool RunUnits(const PointTask& task, size_t phase, const PhaseContext* context, int64_t begin,
              int64_t end, ProgressReporter* progress, const std::atomic<bool>* stop,
              const std::function<void(int64_t, const UnitResult&)>& each) {
  const TaskPhase& p = task.plan().phases[phase];
  for (int64_t b = begin; b < end; b += p.units_per_round) {
    const std::vector<int64_t> units = OwnUnits(b, std::min(end, b + p.units_per_round), 0, 1);
    const auto results = task.Run(phase, context, units, progress, stop);
    if (results.empty() && !units.empty()) return false;
    for (size_t k = 0; k < units.size(); ++k) each(units[k], *results[k]);
  }
  return true;
}

bool AdvancePoint(const PointTask& task, Communicator& comm, TaskPartial& state,
                  const PointControl& control) {
  const int rank = comm.rank(), ranks = comm.size();
  const TaskPlan& plan = task.plan();
  // Where rank 0's partial stands, at every rank.
  size_t phase = 0;
  int64_t done = 0;
  {
    ByteWriter w;
    w.Put<uint64_t>(state.phase);
    w.Put<int64_t>(state.done);
    const std::string b = comm.Broadcast(rank == 0 ? w.Take() : std::string());
    ByteReader r(b, "the point's state");
    phase = r.Get<uint64_t>();
    done = r.Get<int64_t>();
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
  // A resumed point's work already done counts as done.
  if (rank == 0 && control.progress) control.progress->Add(state.Images(plan));

  std::string outgoing;
  std::vector<std::string> incoming;
  for (; phase < plan.phases.size(); ++phase, done = 0) {
    const TaskPhase& p = plan.phases[phase];
    const int64_t units = p.units();
    std::unique_ptr<PhaseContext> context;
    if (p.needs_context && done < units) {
      std::string bytes;
      RunTogether(comm, nullptr, [&] {
        if (rank == 0) bytes = task.ContextBytes(phase, state);
      });
      if (ranks > 1) comm.BroadcastInPlace(bytes);
      RunTogether(comm, nullptr, [&] { context = task.MakeContext(phase, bytes); });
    }
    while (done < units) {
      const int64_t base = done;
      const int64_t round_end = std::min(units, base + p.units_per_round * ranks);
      const std::vector<int64_t> own = OwnUnits(base, round_end, rank, ranks);
      std::vector<std::unique_ptr<UnitResult>> mine;
      if (RunTogether(comm, control.stop, [&] {
            mine = task.Run(phase, context.get(), own, rank == 0 ? control.progress : nullptr,
                            control.stop);
          })) {
        maybe_checkpoint(true);
        return false;
      }
      // Rank 0 folds in unit order; the first Error it meets fails the point once every rank
      // has sent what the round holds.
      std::optional<std::string> error;
      auto fold = [&](int64_t unit, const UnitResult& result) {
        if (error) return;
        try {
          task.Fold(phase, unit, result, state);
          state.done = unit + 1;
        } catch (const Error& e) {
          error = e.what();
        }
      };
      int64_t others = 0;
      if (p.small_results) {
        if (ranks > 1) {
          ByteWriter w(std::move(outgoing));
          if (rank != 0)
            for (const auto& m : mine) m->Write(w);
          outgoing = w.Take();
          comm.GatherInto(outgoing, incoming);
        }
        if (rank == 0) {
          std::vector<std::optional<ByteReader>> in(static_cast<size_t>(ranks));
          for (int r = 1; r < ranks; ++r)
            in[static_cast<size_t>(r)].emplace(incoming[static_cast<size_t>(r)],
                                               "the results of rank " + std::to_string(r));
          for (int64_t u = base; u < round_end; ++u) {
            const int r = static_cast<int>((u - base) % ranks);
            const size_t k = static_cast<size_t>((u - base) / ranks);
            if (r == 0) {
              fold(u, *mine[k]);
              continue;
            }
            const auto result = task.ReadUnit(phase, *in[static_cast<size_t>(r)]);
            fold(u, *result);
            others += p.Images(u, u + 1);
          }
          for (int r = 1; r < ranks; ++r) in[static_cast<size_t>(r)]->ExpectEnd();
        }
      } else {
        // Slot by slot: one unit from each rank per message, in rank order.
        for (int64_t slot = base; slot < round_end; slot += ranks) {
          const size_t k = static_cast<size_t>((slot - base) / ranks);
          if (rank == 0) fold(slot, *mine[k]);
          if (ranks == 1) continue;
          ByteWriter w(std::move(outgoing));
          if (rank != 0 && k < mine.size()) mine[k]->Write(w);
          outgoing = w.Take();
          comm.GatherInto(outgoing, incoming);
          if (rank != 0) continue;
          for (int r = 1; r < ranks && slot + r < round_end; ++r) {
            ByteReader in(incoming[static_cast<size_t>(r)],
                          "the results of rank " + std::to_string(r));
            const auto result = task.ReadUnit(phase, in);
            in.ExpectEnd();
            fold(slot + r, *result);
            others += p.Images(slot + r, slot + r + 1);
          }
        }
      }
      RunTogether(comm, nullptr, [&] {
        if (error) throw Error(*error);
      });
      if (rank == 0) {
        STEREOBS_CHECK_EQ(state.done, round_end);
        if (control.progress) control.progress->Add(others);
      }
      done = round_end;
      maybe_checkpoint(false);
    }
    if (rank == 0) {
      state.phase = phase + 1;
      state.done = 0;
    }
  }
  return true;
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

PointOutcome RecordPoint(const PointTask& task, const TaskPartial& partial, size_t k,
                         const SweepPoint& point, StudyResults& results, double seconds) {
  std::unique_ptr<PointRecord> record;
  try {
    record = task.Finish(partial);
    record->Check();
  } catch (const Error& e) {
    return RecordFailure(k, point, e.what(), results);
  }
  const size_t first = results.AddPoint(k, point, *record, seconds);
  PointOutcome outcome;
  outcome.index = k;
  outcome.point = &point;
  outcome.table = record->ConsoleTable(point);
  outcome.warning = record->Warning(point);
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
  const Task& kind = TaskOf(config);
  const std::vector<SweepPoint> points = config.SweepPoints();
  for (size_t k = 0; k < points.size(); ++k) {
    const auto point_start = Clock::now();
    auto fail = [&](const std::string& error) {
      if (!root) return;
      const PointOutcome outcome = RecordFailure(k, points[k], error, *results);
      if (on_point) on_point(outcome);
    };
    std::unique_ptr<PointTask> task;
    std::unique_ptr<TaskPartial> state;
    double seconds_before = 0;  // spent on this point before a resumed run
    const auto elapsed = [&] {
      return seconds_before + std::chrono::duration<double>(Clock::now() - point_start).count();
    };
    bool finished = false;
    try {
      if (RunTogether(comm, stop, [&] {
            task = kind.Build(config.AtPoint(points[k]));
            state = task->NewPartial();
            if (root && settings.checkpoints)
              if (auto saved = settings.checkpoints->Load(k, *task)) {
                state = std::move(saved->partial);
                seconds_before = saved->seconds;
                finished = state->Complete(task->plan());
              }
          }))
        return false;
      PointControl control{progress, stop, {}, settings.checkpoint_seconds};
      if (settings.checkpoints)
        control.checkpoint = [&](const TaskPartial& s) {
          settings.checkpoints->Save(k, *task, s, elapsed());
        };
      if (!AdvancePoint(*task, comm, *state, control)) return false;
    } catch (const CollectiveError& e) {
      fail(e.what());
      continue;
    }
    if (!root) continue;
    // Rank 0 alone: the checkpoint of the finished point, then its result and files.
    try {
      if (settings.checkpoints && !finished)
        settings.checkpoints->Save(k, *task, *state, elapsed());
    } catch (const Error& e) {
      fail(e.what());
      continue;
    }
    const PointOutcome recorded = RecordPoint(*task, *state, k, points[k], *results, elapsed());
    if (on_point) on_point(recorded);
  }
  // The last word on a stop: a signal after the last point still marks the run stopped.
  return !RunTogether(comm, stop, [] {});
}

}  // namespace stereobs::study
