#include <cstdio>
#include <memory>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "stereobs/core/error.h"
#include "stereobs/core/interrupt.h"
#include "stereobs/core/parallel.h"
#include "stereobs/core/progress.h"
#include "stereobs/study/estimation.h"
#include "stereobs/study/plan.h"
#include "stereobs/study/results.h"
#include "stereobs/study/run.h"
#include "stereobs/study/search.h"

namespace stereobs::app {

// stereobs plan: the images per class a study needs for chosen interval widths, from a pilot
// run of each sweep point (study/plan.h, docs/study.md#planning). Nothing is written.
void AddPlanCommand(CLI::App& app) {
  struct Options {
    CommonOptions common;
    study::PlanTargets targets;
    bool json = false;
  };
  auto o = std::make_shared<Options>();
  CLI::App* command = app.add_subcommand(
      "plan",
      "Before a study: the images per class each observer needs for an SNR and an AUC "
      "interval of a chosen width, and for training error within 5 %, from a pilot run");
  o->common.AddTo(*command);
  command
      ->add_option("--snr-within", o->targets.snr_within,
                   "Half-width of the SNR interval to plan for (default 0.1)")
      ->check(CLI::PositiveNumber);
  command
      ->add_option("--auc-within", o->targets.auc_within,
                   "Half-width of the AUC interval to plan for (default 0.02)")
      ->check(CLI::Range(1e-6, 0.5));
  command
      ->add_option("--pilot", o->targets.pilot,
                   "Images per class of the pilot run (default: 1.5 times what the observers "
                   "need to train, at least 500)")
      ->check(CLI::Range(int64_t{4}, int64_t{100000000}));
  command->add_flag("--json", o->json, "Print the plan as JSON instead of a table");
  command->final_callback([o] {
    StopOnSignals stop;
    const Config config = o->common.Load();
    if (study::IsEstimation(config) || study::IsSearch(config))
      throw Error("stereobs plan is for detection studies; study.task = \"" +
                  config.GetString("study.task") + "\" has its own image counts (docs/" +
                  config.GetString("study.task") + ".md)");
    ThreadLimit threads(o->common.threads);
    study::CheckStudy(config, threads.threads());
    const std::vector<SweepPoint> points = config.SweepPoints();
    nlohmann::json doc = nlohmann::json::array();
    for (const SweepPoint& point : points) {
      const Config c = config.AtPoint(point);
      const int64_t pilot = o->targets.pilot > 0 ? o->targets.pilot : study::DefaultPilotImages(c);
      ProgressReporter progress(2 * pilot, "pilot");
      study::PointPlan plan;
      try {
        plan = study::PlanPoint(c, o->targets, &progress, &stop.flag());
      } catch (const Error&) {
        progress.Done();
        if (stop.signal()) throw ExitStatus{128 + stop.signal()};
        throw;
      }
      progress.Done();
      const std::string label = study::PointLabel(point);
      if (o->json) {
        nlohmann::json observers = nlohmann::json::array();
        for (const study::ObserverPlan& p : plan.observers)
          observers.push_back({{"name", p.name},
                               {"dimension", p.dimension},
                               {"hotelling_rule", p.hotelling_rule},
                               {"pilot_snr", p.pilot_snr},
                               {"pilot_snr_ci", {p.pilot_snr_low, p.pilot_snr_high}},
                               {"pilot_held_out", p.pilot_held_out},
                               {"expected_held_out", p.expected_held_out},
                               {"expected_auc", p.expected_auc},
                               {"snr_half_width", p.snr_half_width},
                               {"auc_half_width", p.auc_half_width},
                               {"images_for_snr", p.images_for_snr},
                               {"images_for_auc", p.images_for_auc},
                               {"images_for_training", p.images_for_training}});
        doc.push_back({{"label", label},
                       {"pilot_images", plan.pilot_images},
                       {"configured_images", plan.configured_images},
                       {"snr_within", o->targets.snr_within},
                       {"auc_within", o->targets.auc_within},
                       {"observers", observers}});
        continue;
      }
      if (!label.empty()) std::printf("\npoint: %s\n", label.c_str());
      std::fputs(study::FormatPlan(plan, o->targets).c_str(), stdout);
      std::fflush(stdout);
    }
    if (o->json) {
      std::fputs((doc.dump(2) + "\n").c_str(), stdout);
      if (std::fflush(stdout) != 0) throw Error("cannot write the plan to standard output");
    }
  });
}

}  // namespace stereobs::app
