#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <optional>

#include "commands.h"
#include "mpi_session.h"
#include "stereobs/core/error.h"
#include "stereobs/core/files.h"
#include "stereobs/core/interrupt.h"
#include "stereobs/core/memory.h"
#include "stereobs/core/parallel.h"
#include "stereobs/core/process.h"
#include "stereobs/io/config_json.h"
#include "stereobs/io/output_directory.h"
#include "stereobs/study/checkpoint.h"
#include "stereobs/study/comparisons.h"
#include "stereobs/study/estimation.h"
#include "stereobs/study/pipeline.h"
#include "stereobs/study/results.h"
#include "stereobs/study/run.h"
#include "stereobs/study/shards.h"
#include "stereobs/study/study_config.h"

namespace stereobs::app {
namespace {

namespace fs = std::filesystem;

// The report: scripts/report.py with Debian's python3 and matplotlib, started from an argument
// vector (no shell sees the directory's name).
void BuildReport(const std::string& dir, bool required) {
  const std::string script = std::string(STEREOBS_SOURCE_DIR) + "/scripts/report.py";
  const std::string python = "/usr/bin/python3";
  if (!fs::exists(python) || !fs::exists(script)) {
    if (required) throw Error("the report needs " + python + " and " + script);
    std::printf("no report: %s or %s is missing\n", python.c_str(), script.c_str());
    return;
  }
  const int status = RunProgram({python, script, dir});
  if (status != 0) {
    if (required)
      throw Error("building the report of '" + dir + "' failed (status " + std::to_string(status) +
                  ")");
    std::printf("the report could not be built (status %d); the results are complete\n", status);
  }
}

// A study directory `report` can read: results.json there, parseable, and complete.
void CheckStudyDirectory(const std::string& dir) {
  const nlohmann::json doc = study::ReadResults(
      dir, "study (no results.json); run 'stereobs run --out " + dir + "' first");
  if (!doc.value("complete", false))
    throw Error("the study in '" + dir + "' is incomplete (" +
                std::to_string(doc["points"].size()) + " points finished" +
                (doc.contains("stopped") ? ", stopped by " + doc["stopped"].get<std::string>()
                                         : std::string()) +
                "); the report needs a complete study");
}

struct RunOptions {
  CommonOptions common;
  std::string out = "out/study";
  bool force = false;
  std::string resume;                  // a stopped study's directory
  std::string shard, pass = "points";  // K/N and its pass
  std::vector<std::string> training;   // the training shards, for --pass test
  double checkpoint_every = 300;
  bool no_report = false;  // leave report.html to a later `stereobs report DIR`
};

// The configuration of the stopped study in `dir`, from its results.json.
Config ResumedConfig(const std::string& dir) {
  const nlohmann::json doc = study::ReadResults(dir, "study to resume (no results.json)");
  const fs::path path = fs::path(dir) / "results.json";
  const std::string version = doc.value("software", nlohmann::json::object()).value("version", "");
  if (version != STEREOBS_VERSION)
    throw Error("the study in '" + dir + "' was run by stereobs " + version +
                "; this is stereobs " STEREOBS_VERSION ", which cannot resume it");
  if (doc.value("complete", false))
    throw Error("the study in '" + dir + "' is already complete; nothing to resume");
  Config config(study::StudySchema());
  config.MergeString(doc["config_toml"].get<std::string>(), path.string());
  return config;
}

void CheckDiskSpace(const io::OutputDirectory& out, size_t points) {
  // The outputs are small (statistics, covariance images, example pairs): ask for 64 MiB per
  // point and refuse a disk with less.
  std::error_code ec;
  const auto space = fs::space(out.path(), ec);
  const uintmax_t needed = uintmax_t{64} << 20;
  if (!ec && space.available < needed * points)
    throw Error("'" + out.final_path().string() + "' has " + FormatBytes(space.available) +
                " free; the study needs about " + FormatBytes(needed * points));
}

// What each finished point prints.
std::function<void(const study::PointOutcome&)> PrintPoints(ProgressReporter& progress) {
  auto warned = std::make_shared<bool>(false);  // once per run: all are in results.json
  return [&progress, warned](const study::PointOutcome& point) {
    progress.Interrupt();
    if (!point.warning.empty() && !*warned) {
      std::fprintf(stderr, "stereobs: warning: %s\n", point.warning.c_str());
      *warned = true;
    }
    if (point.failed) {
      const std::string label = study::PointLabel(*point.point);
      std::printf("\npoint %zu%s failed: %s\n", point.index,
                  label.empty() ? "" : (" (" + label + ")").c_str(), point.error.c_str());
    } else {
      std::fputs(point.table.c_str(), stdout);
      std::fputs(point.comparisons.c_str(), stdout);
    }
    std::fflush(stdout);
  };
}

void RunShardCommand(const RunOptions& o, StopOnSignals& stop) {
  if (MpiSession* mpi = CurrentMpiSession(); mpi && mpi->comm().size() > 1)
    throw Error("--shard is for array jobs of single processes; under mpirun, leave it out");
  const study::ShardSpec spec = study::ParseShard(o.shard, o.pass);
  const Config config = o.common.Load();
  ThreadLimit threads(o.common.threads);
  study::CheckStudy(config, threads.threads());
  io::OutputDirectory out = io::OutputDirectory::Open(o.out, o.force);
  const int64_t images = study::ShardImages(config, spec);
  ProgressReporter progress(images, "shard " + o.shard + " (" + o.pass + ")");
  const bool complete =
      study::RunShard(config, spec, out.path(), o.training, &progress, &stop.flag());
  progress.Done();
  if (!complete) {
    stop.KeepUntilExit();
    const int signal = stop.signal() ? stop.signal() : SIGTERM;
    std::fprintf(stderr, "stereobs: shard %s stopped by %s; run it again\n", o.shard.c_str(),
                 SignalName(signal).c_str());
    throw ExitStatus{128 + signal};
  }
  out.Commit();
  if (images == 0) {
    const size_t points = config.SweepPoints().size();
    std::printf(
        "shard %s (pass %s) had no work: the study splits into fewer parts than shards (%s); "
        "its empty part is in %s, and merge takes it with the others\n",
        o.shard.c_str(), o.pass.c_str(),
        o.pass == "points"
            ? (std::to_string(points) + " sweep point" + (points == 1 ? "" : "s")).c_str()
            : "each point's training groups or test images",
        out.final_path().c_str());
    return;
  }
  std::printf("shard %s (pass %s) finished in %s\n", o.shard.c_str(), o.pass.c_str(),
              out.final_path().c_str());
}

void RunStudy(const RunOptions& o) {
  StopOnSignals stop;  // first: a signal during the checks below stops the run too
  if (!o.shard.empty()) return RunShardCommand(o, stop);
  if (!o.training.empty())
    throw Error("--training is for --shard K/N --pass P, a pass after the first");
  if (!o.resume.empty() && (o.common.config_path || !o.common.sets.empty()))
    throw Error(
        "--resume continues the study in DIR with the configuration it began with "
        "(DIR/results.json); leave out --config and --set");
  MpiSession* mpi = CurrentMpiSession();
  study::LocalCommunicator local;
  study::Communicator& comm = mpi ? mpi->comm() : local;
  const bool root = comm.rank() == 0;
  ThreadLimit threads(o.common.threads);

  // Each step that can fail is agreed by every rank, so that an error on one ends all.
  std::optional<Config> config;
  int64_t images = 0;
  study::RunTogether(comm, nullptr, [&] {
    config = o.resume.empty() ? o.common.Load() : ResumedConfig(o.resume);
    // Every point is checked before any runs, so a bad sweep value fails at once.
    images = study::CheckStudy(*config, threads.threads());
  });
  const size_t points = config->SweepPoints().size();
  std::optional<io::OutputDirectory> out;
  std::unique_ptr<study::StudyResults> results;
  std::unique_ptr<study::CheckpointStore> checkpoints;
  study::RunTogether(comm, nullptr, [&] {
    if (!root) return;
    out.emplace(o.resume.empty() ? io::OutputDirectory::Open(o.out, o.force)
                                 : io::OutputDirectory::Reopen(o.resume));
    CheckDiskSpace(*out, points);
    results = std::make_unique<study::StudyResults>(out->path(), *config, threads.threads());
    results->set_ranks(comm.size());
    checkpoints = std::make_unique<study::CheckpointStore>(out->path(), *config);
    results->Save(false);
  });

  std::unique_ptr<ProgressReporter> progress;
  if (root) progress = std::make_unique<ProgressReporter>(images, "study");
  const auto start = std::chrono::steady_clock::now();
  const bool complete = study::RunStudyPoints(
      *config, results.get(), progress.get(), &stop.flag(),
      root ? PrintPoints(*progress) : std::function<void(const study::PointOutcome&)>{},
      {&comm, checkpoints.get(), o.checkpoint_every});

  // Rank 0 ends the study; every rank then leaves with its status.
  int status = 0;
  study::RunTogether(comm, nullptr, [&] {
    if (!root) return;
    progress->Done();
    const fs::path dir = out->path();
    if (!complete) {
      stop.KeepUntilExit();
      const int signal = stop.signal() ? stop.signal() : SIGTERM;
      results->Save(false, SignalName(signal));
      std::fprintf(
          stderr,
          "stereobs: stopped by %s: %zu of %zu points finished and kept in %s (marked "
          "incomplete)%s; go on with: stereobs run --resume %s\n",
          SignalName(signal).c_str(), results->finished(), points, (dir / "results.json").c_str(),
          out->staged()
              ? ("; the previous study in " + out->final_path().string() + " is unchanged").c_str()
              : "",
          dir.c_str());
      status = 128 + signal;
      return;
    }
    results->Save(true);
    checkpoints->RemoveAll();
    out->Commit();
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("\n%lld images in %.1f s (%.1f images/s, peak memory %s%s); results in %s\n",
                static_cast<long long>(results->images()), seconds,
                static_cast<double>(results->images()) / seconds,
                FormatBytes(PeakMemoryBytes()).c_str(),
                comm.size() > 1 ? (", " + std::to_string(comm.size()) + " ranks").c_str() : "",
                (out->final_path() / "results.json").c_str());
    if (results->failed() > 0) {
      std::fprintf(stderr, "stereobs: %zu of %zu points failed; their errors are in %s\n",
                   results->failed(), points, (out->final_path() / "results.json").c_str());
      status = kExitPointsFailed;
    }
  });
  // What each rank sent, for the cluster benchmark and the curious.
  {
    ByteWriter w;
    w.Put<uint64_t>(comm.bytes_sent());
    const std::vector<std::string> sent = comm.Gather(w.Take());
    if (root && comm.size() > 1) {
      std::string line = "bytes sent per rank:";
      for (const std::string& b : sent) {
        ByteReader r(b, "a rank's count");
        line += " " + std::to_string(r.Get<uint64_t>());
      }
      std::printf("%s (%zu points)\n", line.c_str(), points);
    }
  }
  ByteWriter w;
  w.Put<int32_t>(status);
  const std::string agreed = comm.Broadcast(w.Take());
  status = ByteReader(agreed, "the exit status").Get<int32_t>();
  if (status != 0) throw ExitStatus{status};
  std::fflush(stdout);
  if (root && !o.no_report) BuildReport(out->final_path().string(), /*required=*/false);
}

void MergeCommand(const std::vector<std::string>& dirs, const std::string& out_dir, bool force,
                  int thread_count, bool report) {
  ThreadLimit threads(thread_count);
  const Config config = study::ReadShardConfig(dirs);
  io::OutputDirectory out = io::OutputDirectory::Open(out_dir, force);
  const size_t points = config.SweepPoints().size();
  CheckDiskSpace(out, points);
  study::StudyResults results(out.path(), config, threads.threads());
  results.Save(false);
  ProgressReporter progress(static_cast<int64_t>(points), "merge");
  const auto print = PrintPoints(progress);
  study::MergeShards(dirs, config, results, [&](const study::PointOutcome& point) {
    progress.Add(1);
    print(point);
  });
  progress.Done();
  results.Save(true);
  out.Commit();
  std::printf("\n%zu shards merged into %s\n", dirs.size(),
              (out.final_path() / "results.json").c_str());
  if (results.failed() > 0) {
    std::fprintf(stderr, "stereobs: %zu of %zu points failed; their errors are in %s\n",
                 results.failed(), points, (out.final_path() / "results.json").c_str());
    throw ExitStatus{kExitPointsFailed};
  }
  std::fflush(stdout);
  if (report) BuildReport(out.final_path().string(), /*required=*/false);
}

}  // namespace

void AddRunCommand(CLI::App& app) {
  auto o = std::make_shared<RunOptions>();
  CLI::App* command = app.add_subcommand(
      "run",
      "Run a study: generate, render, display and observe every image, and report "
      "SNR and AUC per observer");
  o->common.AddTo(*command);
  command->add_option("--out", o->out, "Output directory (default out/study)");
  command->add_flag("--force", o->force,
                    "Replace a study already in --out (kept until the new one is finished)");
  command
      ->add_option("--resume", o->resume,
                   "Go on with the stopped study in DIR, skipping its finished work")
      ->excludes("--out");
  command
      ->add_option("--checkpoint-every", o->checkpoint_every,
                   "Save the point in progress at least this often, in seconds (default 300)")
      ->check(CLI::PositiveNumber);
  CLI::Option* shard =
      command
          ->add_option("--shard", o->shard,
                       "Run shard K of N (K/N) of the study for an array job; see --pass")
          ->excludes("--resume")
          ->check([](const std::string& v) {
            return v.empty() ? std::string("--shard needs K/N with 1 <= K <= N, e.g. 3/8")
                             : std::string();
          });
  command
      ->add_option("--pass", o->pass,
                   "With --shard: points (whole sweep points, default), or train then test "
                   "(each point's images in two passes; the search task's in three: train, "
                   "normalize, test)")
      ->check(CLI::IsMember({"points", "train", "normalize", "test"}))
      ->needs(shard);
  command
      ->add_option("--training", o->training,
                   "With --pass test (or normalize): every shard's directory of the pass before")
      ->take_all();
  command->add_flag("--no-report", o->no_report,
                    "Write the results without report.html and its figures (stereobs report "
                    "DIR builds them later)");
  command->final_callback([o] { RunStudy(*o); });
}

void AddMergeCommand(CLI::App& app) {
  struct Options {
    std::string out;
    std::vector<std::string> shards;
    bool force = false;
    bool no_report = false;
    int threads = 0;
  };
  auto o = std::make_shared<Options>();
  CLI::App* command = app.add_subcommand(
      "merge", "Merge the shards of a study (stereobs run --shard) into one results directory");
  command->add_option("out", o->out, "The results directory to write")->required();
  command->add_option("shards", o->shards, "Every shard's directory")->required();
  command->add_flag("--force", o->force, "Replace a study already in OUT");
  command->add_option("--threads", o->threads, "Worker threads (default: all cores)")
      ->check(CLI::NonNegativeNumber);
  command->add_flag("--no-report", o->no_report,
                    "Write the results without report.html and its figures (stereobs report "
                    "DIR builds them later)");
  command->final_callback(
      [o] { MergeCommand(o->shards, o->out, o->force, o->threads, !o->no_report); });
}

void AddReportCommand(CLI::App& app) {
  auto dir = std::make_shared<std::string>();
  CLI::App* command =
      app.add_subcommand("report", "Rebuild DIR/report.html and its figures from a study's files");
  command->add_option("dir", *dir, "The study's output directory")->required();
  command->final_callback([dir] {
    CheckStudyDirectory(*dir);
    const io::DirectoryLock lock = io::DirectoryLock::Acquire(*dir);
    BuildReport(*dir, /*required=*/true);
  });
}

}  // namespace stereobs::app
