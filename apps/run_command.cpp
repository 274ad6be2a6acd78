#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>

#include "commands.h"
#include "stereobs/core/error.h"
#include "stereobs/core/parallel.h"
#include "stereobs/io/config_json.h"
#include "stereobs/io/npy.h"
#include "stereobs/io/png.h"
#include "stereobs/study/pipeline.h"

namespace stereobs::app {
namespace {

std::atomic<bool> g_stop{false};
extern "C" void OnInterrupt(int) { g_stop = true; }

struct RunOptions {
  CommonOptions common;
  std::string out = "out/study";
  bool force = false;
};

void WriteMatrix(const std::filesystem::path& npy, const std::filesystem::path& png,
                 const Eigen::MatrixXd& m) {
  std::vector<double> values(static_cast<size_t>(m.size()));
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c)
      values[static_cast<size_t>(r * m.cols() + c)] = m(r, c);
  io::WriteNpy(npy.string(), values, {m.rows(), m.cols()});
  // Gray from -max|K| (black) through 0 (mid gray) to +max|K| (white).
  const double scale = std::max(1e-300, m.cwiseAbs().maxCoeff());
  Image<uint8_t> img(m.cols(), m.rows());
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c)
      img(c, r) = static_cast<uint8_t>(std::lround(127.5 + 127.5 * m(r, c) / scale));
  io::WritePngGray(png.string(), img);
}

void RunStudy(const RunOptions& o) {
  const Config config = o.common.Load();
  ThreadLimit threads(o.common.threads);
  const std::filesystem::path dir(o.out);
  if (std::filesystem::exists(dir / "results.json") && !o.force)
    throw Error("'" + o.out +
                "' already holds a study (results.json); choose another --out or "
                "pass --force to replace it");
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw Error("cannot create output directory '" + o.out + "': " + ec.message());
  std::filesystem::remove(dir / "results.json", ec);

  const study::StudyPipeline pipeline(config);
  const auto start = std::chrono::steady_clock::now();
  ProgressReporter progress(
      2 * pipeline.images_per_class() * (config.GetBool("observer.resubstitution") ? 2 : 1),
      "study");
  g_stop = false;
  auto previous = std::signal(SIGINT, OnInterrupt);
  study::StudyResult result = pipeline.Run(&progress, &g_stop);
  std::signal(SIGINT, previous);
  progress.Done();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!result.complete)
    throw Error("stopped after " + std::to_string(result.images) +
                " images; no results were written");

  nlohmann::json observers = nlohmann::json::array();
  std::ofstream csv(dir / "summary.csv");
  csv << "observer,dimension,snr,snr_corrected,snr_ci_low,snr_ci_high,auc,auc_ci_low,auc_ci_high,"
         "statistic_snr,auc_from_snr\n";
  std::printf("\n%-18s %5s  %-24s %-24s\n", "observer", "dim", "SNR (corrected) [CI]", "AUC [CI]");
  for (const study::ObserverResult& r : result.observers) {
    std::string file = r.spec.name;
    for (char& ch : file)
      if (ch == ':') ch = '_';
    io::WriteNpy((dir / ("statistics_" + file + "_absent.npy")).string(), r.statistics[0],
                 {static_cast<int64_t>(r.statistics[0].size())});
    io::WriteNpy((dir / ("statistics_" + file + "_present.npy")).string(), r.statistics[1],
                 {static_cast<int64_t>(r.statistics[1].size())});
    observers.push_back({{"name", r.spec.name},
                         {"view", observer::ViewName(r.spec.view)},
                         {"kind", r.spec.kind == observer::Kind::kCho ? "cho" : "hotelling"},
                         {"dimension", r.dimension},
                         {"train", {{"absent", r.train[0]}, {"present", r.train[1]}}},
                         {"test", {{"absent", r.test[0]}, {"present", r.test[1]}}},
                         {"snr",
                          {{"plug_in", r.snr.snr},
                           {"d2", r.snr.d2},
                           {"corrected", r.snr.snr_corrected},
                           {"snr2_corrected", r.snr.snr2_corrected},
                           {"ci", {r.snr.ci_low, r.snr.ci_high}},
                           {"confidence", r.snr.confidence}}},
                         {"auc",
                          {{"value", r.auc.auc},
                           {"variance", r.auc.variance},
                           {"ci", {r.auc.ci_low, r.auc.ci_high}},
                           {"confidence", r.auc.confidence}}},
                         {"statistic_snr", r.statistic_snr},
                         {"auc_from_snr", r.auc_from_snr},
                         {"statistics",
                          {{"absent", "statistics_" + file + "_absent.npy"},
                           {"present", "statistics_" + file + "_present.npy"}}}});
    csv << r.spec.name << "," << r.dimension << "," << r.snr.snr << "," << r.snr.snr_corrected
        << "," << r.snr.ci_low << "," << r.snr.ci_high << "," << r.auc.auc << "," << r.auc.ci_low
        << "," << r.auc.ci_high << "," << r.statistic_snr << "," << r.auc_from_snr << "\n";
    char snr[64], auc[64];
    std::snprintf(snr, sizeof snr, "%.3f [%.3f, %.3f]", r.snr.snr_corrected, r.snr.ci_low,
                  r.snr.ci_high);
    std::snprintf(auc, sizeof auc, "%.3f [%.3f, %.3f]", r.auc.auc, r.auc.ci_low, r.auc.ci_high);
    std::printf("%-18s %5lld  %-24s %-24s\n", r.spec.name.c_str(),
                static_cast<long long>(r.dimension), snr, auc);
  }
  const study::Diagnostics& d = result.diagnostics;
  WriteMatrix(dir / "covariance_left.npy", dir / "covariance_left.png", d.left_covariance);
  WriteMatrix(dir / "covariance_stereo.npy", dir / "covariance_stereo.png", d.stereo_covariance);

  nlohmann::json doc;
  doc["software"] = {{"name", "stereobs"}, {"version", STEREOBS_VERSION}};
  doc["complete"] = true;
  doc["images"] = result.images;
  doc["seconds"] = seconds;
  doc["threads"] = threads.threads();
  doc["roi"] = {{"left", {result.roi[0].x0, result.roi[0].y0, result.roi[0].size}},
                {"right", {result.roi[1].x0, result.roi[1].y0, result.roi[1].size}}};
  doc["signal_pixel"] = {{"left", {result.signal_pixel_x[0], result.signal_pixel_y[0]}},
                         {"right", {result.signal_pixel_x[1], result.signal_pixel_y[1]}}};
  doc["observers"] = observers;
  doc["diagnostics"] = {{"volume_mean", d.volume_mean},
                        {"volume_variance", d.volume_variance},
                        {"pixel_mean", d.pixel_mean},
                        {"pixel_variance", d.pixel_variance},
                        {"covariance_left", "covariance_left.npy"},
                        {"covariance_stereo", "covariance_stereo.npy"}};
  doc["config"] = io::ConfigToJson(config);
  // Written last and renamed into place, so a results.json is always a complete one.
  io::WriteJson((dir / "results.json.tmp").string(), doc);
  std::filesystem::rename(dir / "results.json.tmp", dir / "results.json");
  std::printf("\n%lld images in %.1f s (%.1f images/s); results in %s\n",
              static_cast<long long>(result.images), seconds,
              static_cast<double>(result.images) / seconds, (dir / "results.json").c_str());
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
  command->add_flag("--force", o->force, "Replace a study already in --out");
  command->final_callback([o] { RunStudy(*o); });
}

}  // namespace stereobs::app
