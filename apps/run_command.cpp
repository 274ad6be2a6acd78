#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

#include "commands.h"
#include "stereobs/core/error.h"
#include "stereobs/core/interrupt.h"
#include "stereobs/core/memory.h"
#include "stereobs/core/parallel.h"
#include "stereobs/core/process.h"
#include "stereobs/io/output_directory.h"
#include "stereobs/study/comparisons.h"
#include "stereobs/study/pipeline.h"
#include "stereobs/study/results.h"
#include "stereobs/study/run.h"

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
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw Error("'" + dir + "' is not a directory");
  const fs::path results = fs::path(dir) / "results.json";
  if (!fs::is_regular_file(results, ec))
    throw Error("'" + dir + "' holds no study (no results.json); run 'stereobs run --out " + dir +
                "' first");
  nlohmann::json doc;
  try {
    std::ifstream in(results);
    doc = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw Error("'" + results.string() + "' is not valid JSON: " + e.what());
  }
  if (!doc.is_object() || !doc.contains("points") || !doc["points"].is_array())
    throw Error("'" + results.string() + "' is not a stereobs study");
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
};

void RunStudy(const RunOptions& o) {
  StopOnSignals stop;  // first: a signal during the checks below stops the run too
  const Config config = o.common.Load();
  ThreadLimit threads(o.common.threads);
  const std::vector<SweepPoint> points = config.SweepPoints();
  // Every point is checked before any runs, so a bad sweep value fails at once.
  const int64_t images = study::CheckStudy(config, threads.threads());

  io::OutputDirectory out = io::OutputDirectory::Open(o.out, o.force);
  // The outputs are small (statistics, covariance images, example pairs): ask for 64 MiB per
  // point and refuse a disk with less.
  std::error_code ec;
  const auto space = fs::space(out.path(), ec);
  const uintmax_t needed = uintmax_t{64} << 20;
  if (!ec && space.available < needed * points.size())
    throw Error("'" + o.out + "' has " + FormatBytes(space.available) +
                " free; the study needs about " + FormatBytes(needed * points.size()));

  study::StudyResults results(out.path(), config, threads.threads());
  results.Save(false);
  ProgressReporter progress(images, "study");
  const auto start = std::chrono::steady_clock::now();
  bool warned = false;  // once per run: every point's warning is in results.json
  study::RunStudyPoints(
      config, results, &progress, &stop.flag(), [&](const study::PointOutcome& point) {
        progress.Interrupt();
        if (!point.warning.empty() && !warned) {
          std::fprintf(stderr, "stereobs: warning: %s\n", point.warning.c_str());
          warned = true;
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
      });
  progress.Done();

  if (const int signal = stop.signal()) {
    results.Save(false, SignalName(signal));
    std::fprintf(
        stderr,
        "stereobs: stopped by %s: %zu of %zu points finished and kept in %s (marked "
        "incomplete)%s\n",
        SignalName(signal).c_str(), results.finished(), points.size(),
        (out.path() / "results.json").c_str(),
        out.staged()
            ? ("; the previous study in " + out.final_path().string() + " is unchanged").c_str()
            : "");
    throw ExitStatus{128 + signal};
  }
  results.Save(true);
  out.Commit();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("\n%lld images in %.1f s (%.1f images/s, peak memory %s); results in %s\n",
              static_cast<long long>(results.images()), seconds,
              static_cast<double>(results.images()) / seconds,
              FormatBytes(PeakMemoryBytes()).c_str(), (out.final_path() / "results.json").c_str());
  if (results.failed() > 0) {
    std::fprintf(stderr, "stereobs: %zu of %zu points failed; their errors are in %s\n",
                 results.failed(), points.size(), (out.final_path() / "results.json").c_str());
    throw ExitStatus{kExitPointsFailed};
  }
  BuildReport(out.final_path().string(), /*required=*/false);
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
  command->final_callback([o] { RunStudy(*o); });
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
