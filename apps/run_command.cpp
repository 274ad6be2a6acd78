#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>

#include "commands.h"
#include "stereobs/core/error.h"
#include "stereobs/core/memory.h"
#include "stereobs/core/parallel.h"
#include "stereobs/io/config_json.h"
#include "stereobs/io/npy.h"
#include "stereobs/io/png.h"
#include "stereobs/io/stereo_images.h"
#include "stereobs/study/pipeline.h"

namespace stereobs::app {
namespace {

std::atomic<bool> g_stop{false};
extern "C" void OnInterrupt(int) { g_stop = true; }

// The report: scripts/report.py with Debian's python3 and matplotlib.
void BuildReport(const std::string& dir, bool required) {
  const std::string script = std::string(STEREOBS_SOURCE_DIR) + "/scripts/report.py";
  const std::string python = "/usr/bin/python3";
  if (!std::filesystem::exists(python) || !std::filesystem::exists(script)) {
    if (required) throw Error("the report needs " + python + " and " + script);
    std::printf("no report: %s or %s is missing\n", python.c_str(), script.c_str());
    return;
  }
  const std::string command = python + " '" + script + "' '" + dir + "'";
  const int status = std::system(command.c_str());
  if (status != 0) {
    if (required) throw Error("building the report failed (" + command + ")");
    std::printf("the report could not be built (%s); the results are complete\n", command.c_str());
  }
}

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

std::string FileName(const std::string& observer) {
  std::string file = observer;
  for (char& ch : file)
    if (ch == ':') ch = '_';
  return file;
}

// Runs one sweep point, writes its files under `pdir`, and returns its record.
nlohmann::json RunPoint(const Config& config, const SweepPoint& point, size_t index,
                        const std::filesystem::path& dir, ProgressReporter& progress,
                        std::ofstream& csv, bool& complete) {
  const study::StudyPipeline pipeline(config);
  const std::string name = "points/" + [&] {
    char b[16];
    std::snprintf(b, sizeof b, "%03zu", index);
    return std::string(b);
  }();
  const std::filesystem::path pdir = dir / name;
  std::filesystem::create_directories(pdir);
  const auto start = std::chrono::steady_clock::now();
  study::StudyResult result = pipeline.Run(&progress, &g_stop);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  complete = result.complete;
  if (!complete) return {};

  nlohmann::json parameters = nlohmann::json::object();
  std::string label;
  for (const auto& [key, value] : point) {
    parameters[key] = value;
    label += (label.empty() ? "" : ", ") + key + " = " + FormatConfigValue(value);
  }
  std::printf("\n%s%s\n%-18s %5s  %-24s %-24s\n", point.empty() ? "" : "point: ", label.c_str(),
              "observer", "dim", "SNR (corrected) [CI]", "AUC [CI]");
  nlohmann::json observers = nlohmann::json::array();
  for (const study::ObserverResult& r : result.observers) {
    const std::string file = FileName(r.spec.name);
    const std::string absent = name + "/statistics_" + file + "_absent.npy";
    const std::string present = name + "/statistics_" + file + "_present.npy";
    io::WriteNpy((dir / absent).string(), r.statistics[0],
                 {static_cast<int64_t>(r.statistics[0].size())});
    io::WriteNpy((dir / present).string(), r.statistics[1],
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
                         {"statistics", {{"absent", absent}, {"present", present}}}});
    csv << index << ",\"" << label << "\"," << r.spec.name << "," << r.dimension << "," << r.snr.snr
        << "," << r.snr.snr_corrected << "," << r.snr.ci_low << "," << r.snr.ci_high << ","
        << r.auc.auc << "," << r.auc.ci_low << "," << r.auc.ci_high << "," << r.statistic_snr << ","
        << r.auc_from_snr << "\n";
    char snr[64], auc[64];
    std::snprintf(snr, sizeof snr, "%.3f [%.3f, %.3f]", r.snr.snr_corrected, r.snr.ci_low,
                  r.snr.ci_high);
    std::snprintf(auc, sizeof auc, "%.3f [%.3f, %.3f]", r.auc.auc, r.auc.ci_low, r.auc.ci_high);
    std::printf("%-18s %5lld  %-24s %-24s\n", r.spec.name.c_str(),
                static_cast<long long>(r.dimension), snr, auc);
  }
  const study::Diagnostics& d = result.diagnostics;
  WriteMatrix(pdir / "covariance_left.npy", pdir / "covariance_left.png", d.left_covariance);
  WriteMatrix(pdir / "covariance_stereo.npy", pdir / "covariance_stereo.png", d.stereo_covariance);
  // An example stereo pair as displayed: image 0 of the signal-present class, full frame.
  const study::ExamplePair example = pipeline.Example({object::Hypothesis::kPresent, 0});
  io::WriteStereoPngs((pdir / "example_").string(), example.shown.left, example.shown.right,
                      example.png_scale);
  return {{"index", index},
          {"parameters", parameters},
          {"label", label},
          {"directory", name},
          {"images", result.images},
          {"seconds", seconds},
          {"roi",
           {{"left", {result.roi[0].x0, result.roi[0].y0, result.roi[0].size}},
            {"right", {result.roi[1].x0, result.roi[1].y0, result.roi[1].size}}}},
          {"signal_pixel",
           {{"left", {result.signal_pixel_x[0], result.signal_pixel_y[0]}},
            {"right", {result.signal_pixel_x[1], result.signal_pixel_y[1]}}}},
          {"observers", observers},
          {"diagnostics",
           {{"volume_mean", d.volume_mean},
            {"volume_variance", d.volume_variance},
            {"pixel_mean", d.pixel_mean},
            {"pixel_variance", d.pixel_variance},
            {"covariance_left", name + "/covariance_left.npy"},
            {"covariance_stereo", name + "/covariance_stereo.npy"}}},
          {"example",
           {{"left", name + "/example_left.png"},
            {"right", name + "/example_right.png"},
            {"side_by_side_cross", name + "/example_side_by_side_cross.png"},
            {"side_by_side_parallel", name + "/example_side_by_side_parallel.png"},
            {"anaglyph", name + "/example_anaglyph.png"}}}};
}

void RunStudy(const RunOptions& o) {
  const Config config = o.common.Load();
  ThreadLimit threads(o.common.threads);
  const std::vector<SweepPoint> points = config.SweepPoints();
  // Every point is checked before any runs, so a bad sweep value fails at once.
  int64_t images = 0;
  for (const SweepPoint& p : points) {
    const study::StudyPipeline check(config.AtPoint(p));
    images += 2 * check.images_per_class() * (config.GetBool("observer.resubstitution") ? 2 : 1);
  }
  const std::filesystem::path dir(o.out);
  if (std::filesystem::exists(dir / "results.json") && !o.force)
    throw Error("'" + o.out +
                "' already holds a study (results.json); choose another --out or "
                "pass --force to replace it");
  CreateOutputDirectory(o.out);
  std::error_code ec;
  std::filesystem::remove(dir / "results.json", ec);
  std::filesystem::remove_all(dir / "points", ec);
  // The outputs are small (statistics, covariance images, example pairs): ask for 64 MiB per
  // point and refuse a disk with less.
  const auto space = std::filesystem::space(dir, ec);
  const uintmax_t needed = uintmax_t{64} << 20;
  if (!ec && space.available < needed * points.size())
    throw Error("'" + o.out + "' has " + FormatBytes(space.available) +
                " free; the study needs about " + FormatBytes(needed * points.size()));

  std::ofstream csv(dir / "summary.csv");
  csv << "point,parameters,observer,dimension,snr,snr_corrected,snr_ci_low,snr_ci_high,auc,"
         "auc_ci_low,auc_ci_high,statistic_snr,auc_from_snr\n";
  ProgressReporter progress(images, "study");
  g_stop = false;
  auto previous = std::signal(SIGINT, OnInterrupt);
  const auto start = std::chrono::steady_clock::now();
  nlohmann::json records = nlohmann::json::array();
  bool complete = true;
  for (size_t k = 0; k < points.size() && complete; ++k) {
    nlohmann::json record =
        RunPoint(config.AtPoint(points[k]), points[k], k, dir, progress, csv, complete);
    if (complete) records.push_back(std::move(record));
  }
  std::signal(SIGINT, previous);
  progress.Done();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  nlohmann::json sweeps = nlohmann::json::array();
  for (const Sweep& s : config.sweeps()) sweeps.push_back({{"key", s.key}, {"values", s.values}});
  nlohmann::json doc;
  doc["software"] = {{"name", "stereobs"}, {"version", STEREOBS_VERSION}};
  doc["complete"] = complete;
  doc["seconds"] = seconds;
  doc["threads"] = threads.threads();
  doc["peak_memory_bytes"] = PeakMemoryBytes();
  doc["sweep"] = sweeps;
  doc["points"] = records;
  doc["config"] = io::ConfigToJson(config);
  doc["config_toml"] = config.ToToml();
  // Written under another name and renamed into place: a results.json is never half written.
  io::WriteJson((dir / "results.json.tmp").string(), doc);
  std::filesystem::rename(dir / "results.json.tmp", dir / "results.json");
  if (!complete)
    throw Error("stopped: " + std::to_string(records.size()) + " of " +
                std::to_string(points.size()) + " points finished and kept in " +
                (dir / "results.json").string() + " (marked incomplete)");
  int64_t done = 0;
  for (const auto& r : records) done += r["images"].get<int64_t>();
  std::printf("\n%lld images in %.1f s (%.1f images/s, peak memory %s); results in %s\n",
              static_cast<long long>(done), seconds, static_cast<double>(done) / seconds,
              FormatBytes(PeakMemoryBytes()).c_str(), (dir / "results.json").c_str());
  BuildReport(o.out, /*required=*/false);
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

void AddReportCommand(CLI::App& app) {
  auto dir = std::make_shared<std::string>();
  CLI::App* command =
      app.add_subcommand("report", "Rebuild DIR/report.html and its figures from a study's files");
  command->add_option("dir", *dir, "The study's output directory")->required();
  command->final_callback([dir] { BuildReport(*dir, /*required=*/true); });
}

}  // namespace stereobs::app
