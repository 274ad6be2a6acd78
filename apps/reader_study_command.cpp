// stereobs reader-study make | serve: a human reader study on the study's own images
// (docs/readers.md). make writes the study directory; serve runs readers' sessions in their
// browsers, over cpp-httplib (Debian's libcpp-httplib-dev) when the build has it.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "commands.h"
#include "stereobs/core/error.h"
#include "stereobs/core/interrupt.h"
#include "stereobs/readers/reader_study.h"
#include "stereobs/readers/session.h"
#include "stereobs/study/results.h"
#include "stereobs/study/study_config.h"

#ifdef STEREOBS_WITH_HTTP
#include "reader_study_server.h"
#endif

namespace stereobs::app {
namespace {

// "a,b,,c" -> {"a", "b", "c"}
std::vector<std::string> SplitList(const std::string& text) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= text.size()) {
    const size_t end = std::min(text.find(',', start), text.size());
    if (end > start) out.push_back(text.substr(start, end - start));
    start = end + 1;
  }
  return out;
}

// The configuration of the finished study in `dir`, from its results.json.
Config FinishedConfig(const std::string& dir) {
  const nlohmann::json doc = study::ReadResults(dir, "finished study (no results.json)");
  if (!doc.value("complete", false))
    throw Error("the study in '" + dir + "' is not finished; finish it (stereobs run --resume " +
                dir + ") or use --config");
  Config config(study::StudySchema());
  config.MergeString(doc.at("config_toml").get<std::string>(),
                     (std::filesystem::path(dir) / "results.json").string());
  return config;
}

}  // namespace

void AddReaderStudyCommand(CLI::App& app) {
  CLI::App* group = app.add_subcommand(
      "reader-study",
      "Human readers on real stereo displays: make a reader study from a configuration, serve "
      "its sessions to readers' browsers");
  group->require_subcommand(1);

  struct MakeOptions {
    CommonOptions common;
    std::string from, out, task = "rating", scale = "1-5", crosstalk, modalities = "stereo,left",
                           readers;
    bool force = false, no_cue = false;
    int64_t cases = 50, training = 3, point = -1;
    int bits = 8;
    double time_limit = 0;
    int64_t seed = -1;
  };
  auto m = std::make_shared<MakeOptions>();
  CLI::App* make = group->add_subcommand(
      "make",
      "Run the configuration's study and write a reader study: cases (the study's own test "
      "images), training cases, the models' ratings of the same cases");
  m->common.AddTo(*make);
  make->add_option("--out", m->out, "The reader study directory")->required();
  make->add_flag("--force", m->force, "Replace a reader study stereobs wrote in --out");
  make->add_option("--crosstalk", m->crosstalk,
                   "simulated: the images carry the display model's crosstalk (a viewer with "
                   "none of its own); none: the physical display adds its own")
      ->required()
      ->check(CLI::IsMember({"simulated", "none"}));
  make->add_option("--task", m->task, "rating (ROC data) or 2afc")
      ->check(CLI::IsMember({"rating", "2afc"}));
  make->add_option("--scale", m->scale, "The rating scale: 1-5 or 0-100")
      ->check(CLI::IsMember({"1-5", "0-100"}));
  make->add_option("--cases", m->cases, "Test cases per class (2AFC: trials; default 50)");
  make->add_option("--training-cases", m->training,
                   "Training cases per class, shown with feedback (default 3)");
  make->add_option("--bits", m->bits, "PNG bit depth: 8 or 16")->check(CLI::IsMember({8, 16}));
  make->add_option("--modalities", m->modalities,
                   "Blocks each reader reads every case in: stereo, left, right (default "
                   "stereo,left)");
  make->add_flag("--no-cue", m->no_cue, "Do not mark the lesion's location (the study's ROI)");
  make->add_option("--time-limit", m->time_limit, "Seconds each case is shown (default: none)");
  make->add_option("--seed", m->seed, "Seed of the case ids and orders (default: study.seed)");
  make->add_option("--readers", m->readers, "Readers to register now: NAME,NAME,...");
  make->add_option("--point", m->point, "The sweep point to use, when the study sweeps");
  make->add_option("--from", m->from,
                   "A finished study (stereobs run --out DIR): its configuration, and its test "
                   "statistics checked against this run's")
      ->excludes("--config")
      ->excludes("--set");
  make->final_callback([m] {
    readers::ReaderStudyOptions o;
    o.task = m->task == "2afc" ? readers::ReaderTask::kTwoAfc : readers::ReaderTask::kRating;
    o.scale = m->scale == "1-5" ? readers::RatingScale::kFive : readers::RatingScale::kHundred;
    o.crosstalk = m->crosstalk == "simulated" ? readers::CrosstalkInImages::kSimulated
                                              : readers::CrosstalkInImages::kNone;
    o.cases = m->cases;
    o.training_cases = m->training;
    o.bits = m->bits;
    o.modalities = SplitList(m->modalities);
    o.cue = !m->no_cue;
    if (m->time_limit > 0) o.time_limit = m->time_limit;
    if (m->seed >= 0) o.seed = static_cast<uint64_t>(m->seed);
    o.readers = SplitList(m->readers);
    o.point = m->point;
    o.threads = m->common.threads;
    o.from_study = m->from;
    readers::MakeReaderStudy(m->from.empty() ? m->common.Load() : FinishedConfig(m->from), o,
                             m->out, m->force);
    const readers::ReaderStudy study = readers::ReaderStudy::Load(m->out);
    std::printf("reader study in %s: %zu cases, %zu training cases, modalities", m->out.c_str(),
                study.cases().size(), study.training_cases().size());
    for (const std::string& mod : study.modalities()) std::printf(" %s", mod.c_str());
    std::printf("\nserve it with: stereobs reader-study serve %s --reader NAME\n", m->out.c_str());
  });

  struct ServeOptions {
    std::string dir, listen = "127.0.0.1";
    int port = 8080;
    std::vector<std::string> readers;
  };
  auto s = std::make_shared<ServeOptions>();
  CLI::App* serve = group->add_subcommand(
      "serve", "Serve a reader study to readers' browsers: each reader's link carries their token");
  serve->add_option("dir", s->dir, "The reader study directory")->required();
  serve->add_option("--port", s->port, "TCP port (0: any free port; default 8080)")
      ->check(CLI::Range(0, 65535));
  serve->add_option("--listen", s->listen,
                    "Address to listen on (default 127.0.0.1, this machine only; a reading "
                    "room's network address to serve other machines)");
  serve->add_option("--reader", s->readers, "Register a reader (repeatable)");
  serve->final_callback([s] {
    const readers::ReaderStudy study = readers::ReaderStudy::Load(s->dir);
    readers::ReaderRegistry registry = readers::ReaderRegistry::Load(study);
    registry.Add(study, s->readers);
    if (registry.readers().empty())
      throw Error("reader study '" + s->dir + "' has no reader yet: add one with --reader NAME");
#ifdef STEREOBS_WITH_HTTP
    ServeReaderStudy(study, registry, s->listen, s->port);
#else
    throw Error(
        "this build of stereobs has no HTTP server: install Debian's libcpp-httplib-dev and "
        "build again (./dev build)");
#endif
  });
}

}  // namespace stereobs::app
