#include "stereobs/study/results.h"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>

#include "stereobs/core/check.h"
#include "stereobs/core/error.h"
#include "stereobs/core/files.h"
#include "stereobs/core/memory.h"
#include "stereobs/display/profile.h"
#include "stereobs/io/atomic_file.h"
#include "stereobs/io/config_json.h"
#include "stereobs/io/npy.h"
#include "stereobs/io/png.h"
#include "stereobs/io/stereo_images.h"
#include "stereobs/study/record.h"
#include "stereobs/study/study_config.h"
#include "stereobs/study/task.h"

namespace stereobs::study {
namespace {

namespace fs = std::filesystem;

}  // namespace

std::string PointDirectory(size_t index) {
  char b[32];
  std::snprintf(b, sizeof b, "points/%03zu", index);
  return b;
}

nlohmann::json Parameters(const SweepPoint& point) {
  nlohmann::json parameters = nlohmann::json::object();
  for (const auto& [key, value] : point) parameters[key] = value;
  return parameters;
}

double ClippedFraction(const Diagnostics& d) {
  return object::ObjectModel::Clipping{d.clipped_voxels, d.counted_voxels}.fraction();
}

std::string PointWarning(const SweepPoint& point, const StudyResult& result) {
  const Diagnostics& d = result.diagnostics;
  std::string warning = object::ObjectModel::Clipping{d.clipped_voxels, d.counted_voxels}.Warning();
  if (d.clamped_pixels > 0) {
    char text[512];
    std::snprintf(text, sizeof text,
                  "%lld of %lld displayed pixels (%.3g %%) of the signal-absent training images "
                  "had negative luminance from the display profile's crosstalk and were clamped "
                  "to 0 cd/m^2, as light is: the profile's crosstalk takes away more light than "
                  "the pixel has; check its crosstalk table or beta",
                  static_cast<long long>(d.clamped_pixels), static_cast<long long>(d.shown_pixels),
                  100.0 * static_cast<double>(d.clamped_pixels) /
                      static_cast<double>(std::max<int64_t>(d.shown_pixels, 1)));
    warning += (warning.empty() ? "" : "; ") + std::string(text);
  }
  if (const std::string training = observer::TrainingWarning(result.observers); !training.empty())
    warning += (warning.empty() ? "" : "; ") + training;
  const std::string label = PointLabel(point);
  return warning.empty() || label.empty() ? warning : label + ": " + warning;
}

std::string UtcNow() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  char b[32] = "";
  if (gmtime_r(&now, &utc)) std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return b;
}

namespace {}  // namespace

nlohmann::json ReadResults(const std::string& dir, const std::string& missing) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw Error("'" + dir + "' is not a directory");
  const fs::path results = fs::path(dir) / "results.json";
  if (!fs::exists(fs::symlink_status(results, ec)))
    throw Error("'" + dir + "' holds no " + missing);
  nlohmann::json doc;
  try {
    doc =
        nlohmann::json::parse(ReadRegularFile(results.string(), "results file", kMaxTextFileBytes));
  } catch (const nlohmann::json::exception& e) {
    throw Error("'" + results.string() + "' cannot be read as a study's results: " +
                io::JsonErrorInWords(e) + "; run the study again with --force");
  }
  if (!doc.is_object() || !doc.contains("points") || !doc["points"].is_array() ||
      !doc.contains("config_toml") || !doc["config_toml"].is_string())
    throw Error("'" + results.string() + "' is not a stereobs study");
  return doc;
}

std::string CsvNumber(double v) {
  // The shortest digits that read back as the same double: 0.0005, not 0.00050000000000000001.
  char b[32];
  const std::to_chars_result r = std::to_chars(b, b + sizeof b, v);
  return std::string(b, r.ptr);
}

std::string PointLabel(const SweepPoint& point) {
  std::string label;
  for (const auto& [key, value] : point) {
    // A swept integer key keeps its type in the label: "study.seed = 1", not "1.0".
    const KeySpec* spec = StudySchema().Find(key);
    const bool integer = spec && spec->type == ValueType::kInt && value == std::floor(value) &&
                         std::fabs(value) < 9e15;
    label += (label.empty() ? "" : ", ") + key + " = " +
             (integer ? FormatConfigValue(static_cast<int64_t>(value)) : FormatConfigValue(value));
  }
  return label;
}

std::string FormatPointTable(const SweepPoint& point, const StudyResult& result) {
  std::string out;
  char line[256];
  std::snprintf(line, sizeof line, "\n%s%s\n%-18s %5s  %-24s %-24s %-24s %-10s %s\n",
                point.empty() ? "" : "point: ", PointLabel(point).c_str(), "observer", "dim",
                "SNR ideal, corrected", "SNR held-out", "AUC held-out", "eff. ideal",
                "eff. held-out");
  out += line;
  for (const ObserverResult& r : result.observers) {
    char snr[64], held[64], auc[64];
    std::snprintf(snr, sizeof snr, "%.3f [%.3f, %.3f]", r.snr.snr_corrected, r.snr.ci_low,
                  r.snr.ci_high);
    std::snprintf(held, sizeof held, "%.3f [%.3f, %.3f]", r.held_out.estimate, r.held_out.ci_low,
                  r.held_out.ci_high);
    std::snprintf(auc, sizeof auc, "%.3f [%.3f, %.3f]", r.auc.auc, r.auc.ci_low, r.auc.ci_high);
    char ideal[32] = "-", held_eff[32] = "-";
    if (r.efficiency_ideal) std::snprintf(ideal, sizeof ideal, "%.3f", *r.efficiency_ideal);
    if (r.efficiency_held_out)
      std::snprintf(held_eff, sizeof held_eff, "%.3f", *r.efficiency_held_out);
    // An SNR from the held-out images (no correction exists for the observer's rule) is marked.
    if (r.snr_correction == observer::SnrCorrection::kHeldOut)
      std::snprintf(snr, sizeof snr, "(held-out) %.3f", r.snr.snr_corrected);
    std::snprintf(line, sizeof line, "%-18s %5lld  %-24s %-24s %-24s %-10s %s\n",
                  r.spec.name.c_str(), static_cast<long long>(r.dimension), snr, held, auc, ideal,
                  held_eff);
    out += line;
  }
  return out;
}

void CheckFinite(const StudyResult& result) {
  auto check = [](const std::string& what, double v) {
    if (!std::isfinite(v))
      throw Error(what + " is not a finite number (" + std::to_string(v) +
                  "): the statistics degenerated; see docs/reliability.md");
  };
  for (const ObserverResult& r : result.observers) {
    const std::string o = "observer '" + r.spec.name + "': ";
    check(o + "the plug-in SNR", r.snr.snr);
    check(o + "D^2", r.snr.d2);
    check(o + "the corrected SNR", r.snr.snr_corrected);
    check(o + "the corrected SNR^2", r.snr.snr2_corrected);
    check(o + "the SNR interval's lower end", r.snr.ci_low);
    check(o + "the SNR interval's upper end", r.snr.ci_high);
    check(o + "the AUC", r.auc.auc);
    check(o + "the AUC variance", r.auc.variance);
    check(o + "the AUC interval's lower end", r.auc.ci_low);
    check(o + "the AUC interval's upper end", r.auc.ci_high);
    check(o + "the SNR of the test statistics", r.statistic_snr);
    check(o + "the AUC from the SNR", r.auc_from_snr);
    check(o + "the held-out SNR interval's lower end", r.held_out.ci_low);
    check(o + "the held-out SNR interval's upper end", r.held_out.ci_high);
    for (const auto& s : r.statistics)
      for (double v : s) check(o + "a test statistic", v);
    if (r.efficiency_ideal) check(o + "the ideal efficiency", *r.efficiency_ideal);
    if (r.efficiency_held_out) check(o + "the held-out efficiency", *r.efficiency_held_out);
  }
  const Diagnostics& d = result.diagnostics;
  check("the volume mean", d.volume_mean);
  check("the volume variance", d.volume_variance);
  check("the pixel mean", d.pixel_mean);
  check("the pixel variance", d.pixel_variance);
  if (!d.left_covariance.allFinite() || !d.stereo_covariance.allFinite())
    throw Error("the pixel covariance is not finite: the statistics degenerated");
}

const char* CorrectionName(observer::SnrCorrection c) {
  return c == observer::SnrCorrection::kHotelling ? "hotelling" : "held-out";
}

nlohmann::json ObserverJson(const ObserverResult& r) {
  nlohmann::json o = {{"name", r.spec.name},
                      {"view", observer::ViewName(r.spec.view)},
                      {"kind", r.spec.kind->name()},
                      {"dimension", r.dimension},
                      {"train", {{"absent", r.train[0]}, {"present", r.train[1]}}},
                      {"test", {{"absent", r.test[0]}, {"present", r.test[1]}}},
                      {"snr",
                       {{"plug_in", r.snr.snr},
                        {"d2", r.snr.d2},
                        {"corrected", r.snr.snr_corrected},
                        {"snr2_corrected", r.snr.snr2_corrected},
                        {"ci", {r.snr.ci_low, r.snr.ci_high}},
                        {"confidence", r.snr.confidence},
                        {"correction", CorrectionName(r.snr_correction)}}},
                      {"auc",
                       {{"value", r.auc.auc},
                        {"variance", r.auc.variance},
                        {"ci", {r.auc.ci_low, r.auc.ci_high}},
                        {"confidence", r.auc.confidence}}},
                      {"statistic_snr", r.statistic_snr},
                      {"snr_held_out",
                       {{"value", r.held_out.estimate},
                        {"ci", {r.held_out.ci_low, r.held_out.ci_high}},
                        {"standard_error", r.held_out.standard_error},
                        {"confidence", r.held_out.confidence}}},
                      {"auc_from_snr", r.auc_from_snr}};
  if (r.efficiency_ideal) o["efficiency_ideal"] = *r.efficiency_ideal;
  if (r.efficiency_held_out) o["efficiency_held_out"] = *r.efficiency_held_out;
  if (r.training) {
    const observer::TrainingDiagnostic& t = *r.training;
    o["training"] = {{"dimension", t.dimension},
                     {"train", {{"absent", t.train[0]}, {"present", t.train[1]}}},
                     {"predicted_held_out_ratio", t.predicted_ratio},
                     {"observed_held_out_ratio", t.observed_ratio},
                     {"dominated", t.dominated},
                     {"within", observer::TrainingDiagnostic::kWithin},
                     {"train_per_class_for_within", t.train_for_within},
                     {"images_per_class_for_within", t.images_per_class_for_within}};
  }
  return o;
}

StudyResults::StudyResults(fs::path dir, const Config& config, int threads)
    : dir_(std::move(dir)),
      config_(config),
      threads_(threads),
      total_points_(config.SweepPoints().size()),
      start_(std::chrono::steady_clock::now()),
      task_(TaskOf(config)),
      comparisons_(task_.NewComparisons(config)) {
  // A profile is a file beside the configuration: its contents, as the study began with them,
  // belong to the record.
  if (const std::string& name = config.GetString("display.profile"); !name.empty()) {
    const display::DisplayProfile profile = display::ReadDisplayProfile(name);
    display_profile_ = {{"name", profile.name}, {"file", profile.path}, {"toml", profile.text}};
  }
}

size_t StudyResults::AddPoint(size_t index, const SweepPoint& point, const PointRecord& record,
                              double seconds) {
  record.Check();
  const std::string name = PointDirectory(index);
  const fs::path pdir = dir_ / name;
  std::error_code ec;
  fs::create_directories(pdir, ec);
  if (ec) throw Error("cannot create '" + pdir.string() + "': " + ec.message());
  nlohmann::json entry = record.Write(dir_, name, index, point, config_);
  entry["index"] = index;
  entry["parameters"] = Parameters(point);
  entry["label"] = PointLabel(point);
  entry["directory"] = name;
  entry["images"] = record.images();
  entry["seconds"] = seconds;
  points_.push_back(std::move(entry));
  for (std::string& row : record.TableRows(index, point)) table_rows_.push_back(std::move(row));
  if (const std::string w = record.Warning(point); !w.empty()) warnings_.push_back(w);
  finished_.push_back(index);
  images_ += record.images();
  const size_t first = comparisons_->AddPoint(index, point, record);
  Save(false);
  return first;
}

void StudyResults::AddFailure(size_t index, const SweepPoint& point, const std::string& error) {
  failed_.push_back({{"index", index},
                     {"parameters", Parameters(point)},
                     {"label", PointLabel(point)},
                     {"error", error}});
  Save(false);
}

void StudyResults::Save(bool complete, const std::string& stopped) {
  nlohmann::json sweeps = nlohmann::json::array();
  for (const Sweep& s : config_.sweeps()) sweeps.push_back({{"key", s.key}, {"values", s.values}});
  nlohmann::json doc;
  doc["software"] = {{"name", "stereobs"}, {"version", STEREOBS_VERSION}};
  if (const nlohmann::json task = task_.TaskJson(); !task.is_null()) doc["task"] = task;
  doc["complete"] = complete;
  if (!stopped.empty()) doc["stopped"] = stopped;
  doc["points_total"] = total_points_;
  doc["finished_points"] = finished_;
  doc["failed_points"] = failed_;
  doc["images"] = images_;
  doc["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  doc["threads"] = threads_;
  doc["ranks"] = ranks_;
  doc["peak_memory_bytes"] = PeakMemoryBytes();
  doc["saved_at"] = UtcNow();
  doc["sweep"] = sweeps;
  doc["points"] = points_;
  doc["warnings"] = warnings_;
  doc["comparisons"] = comparisons_->ToJson();
  doc["config"] = io::ConfigToJson(config_);
  doc["config_toml"] = config_.ToToml();
  if (!display_profile_.is_null()) doc["display_profile"] = display_profile_;
  // The table first: results.json, the record of what is finished, never names more than the
  // files beside it hold.
  std::string csv = task_.TableHeader(config_);
  for (const std::string& row : table_rows_) csv += row;
  io::WriteTextFile((dir_ / task_.TableFile()).string(), csv);
  if (const std::string c = comparisons_->ToCsv(); !c.empty())
    io::WriteTextFile((dir_ / "comparisons.csv").string(), c);
  io::WriteJson((dir_ / "results.json").string(), doc);
}

}  // namespace stereobs::study
