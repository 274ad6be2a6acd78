#include "stereobs/study/results.h"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>

#include "stereobs/core/check.h"
#include "stereobs/core/error.h"
#include "stereobs/core/memory.h"
#include "stereobs/display/profile.h"
#include "stereobs/io/atomic_file.h"
#include "stereobs/io/config_json.h"
#include "stereobs/io/npy.h"
#include "stereobs/io/png.h"
#include "stereobs/io/stereo_images.h"
#include "stereobs/study/study_config.h"

namespace stereobs::study {
namespace {

namespace fs = std::filesystem;

// summary.csv's columns after the point and one per swept key: each SNR named for what it is.
constexpr const char* kCsvColumns =
    "parameters,observer,dimension,snr_ideal_plug_in,snr_ideal_corrected,snr_ideal_ci_low,"
    "snr_ideal_ci_high,snr_held_out,snr_held_out_ci_low,snr_held_out_ci_high,auc_held_out,"
    "auc_held_out_ci_low,auc_held_out_ci_high,auc_gaussian_from_held_out_snr,snr_correction,"
    "efficiency_ideal,efficiency_held_out\n";

void WriteMatrix(const fs::path& npy, const fs::path& png, const Eigen::MatrixXd& m) {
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

namespace {

void WriteTestStatistics(const fs::path& dir, size_t index, const std::string& label,
                         const StudyResult& result) {
  const auto n = [&](int h) { return result.observers.front().statistics[h].size(); };
  auto case_id = [&](int h, size_t k) {
    return std::string(h ? "present_" : "absent_") +
           std::to_string(result.first_test + static_cast<int64_t>(k));
  };
  // One row per test image: its class and every observer's statistic.
  std::string csv = "case,truth";
  for (const ObserverResult& r : result.observers) {
    csv += ',';
    csv += r.spec.name;
  }
  csv += "\n";
  for (int h = 0; h < 2; ++h)
    for (size_t k = 0; k < n(h); ++k) {
      csv += case_id(h, k);
      csv += ',';
      csv += std::to_string(h);
      for (const ObserverResult& r : result.observers) {
        csv += ',';
        csv += CsvNumber(r.statistics[h][k]);
      }
      csv += '\n';
    }
  io::WriteTextFile((dir / "test_statistics.csv").string(), csv);
  // iMRMC's input: a free-text description with the experiment's size, then "BEGIN DATA:" and
  // rows reader,case,modality,score; the truth rows have reader -1 and modality 0. Readers are
  // the observers' kinds and modalities their inputs, so that stereo against one eye is a
  // comparison of modalities read by the same readers.
  std::vector<std::string> readers, modalities;
  for (const ObserverResult& r : result.observers) {
    const std::string kind = observer::KindName(r.spec.kind),
                      view = observer::ViewName(r.spec.view);
    if (std::find(readers.begin(), readers.end(), kind) == readers.end()) readers.push_back(kind);
    if (std::find(modalities.begin(), modalities.end(), view) == modalities.end())
      modalities.push_back(view);
  }
  std::string imrmc = "stereobs " STEREOBS_VERSION ": the test statistics of point " +
                      std::to_string(index) + (label.empty() ? "" : " (" + label + ")") +
                      "; readers are the model observers' kinds, modalities their inputs, cases "
                      "the test images (truth 1: signal present)\n";
  imrmc += "N0=" + std::to_string(n(0)) + "\nN1=" + std::to_string(n(1)) +
           "\nNR=" + std::to_string(readers.size()) + "\nNM=" + std::to_string(modalities.size()) +
           "\n\nBEGIN DATA:\n";
  for (int h = 0; h < 2; ++h)
    for (size_t k = 0; k < n(h); ++k) {
      imrmc += "-1,";
      imrmc += case_id(h, k);
      imrmc += ",0,";
      imrmc += std::to_string(h);
      imrmc += '\n';
    }
  for (const ObserverResult& r : result.observers)
    for (int h = 0; h < 2; ++h)
      for (size_t k = 0; k < n(h); ++k) {
        imrmc += observer::KindName(r.spec.kind);
        imrmc += ',';
        imrmc += case_id(h, k);
        imrmc += ',';
        imrmc += observer::ViewName(r.spec.view);
        imrmc += ',';
        imrmc += CsvNumber(r.statistics[h][k]);
        imrmc += '\n';
      }
  io::WriteTextFile((dir / "test_statistics.imrmc").string(), imrmc);
}

}  // namespace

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

static const char* CorrectionName(observer::SnrCorrection c) {
  return c == observer::SnrCorrection::kHotelling ? "hotelling" : "held-out";
}

nlohmann::json ObserverJson(const ObserverResult& r) {
  nlohmann::json o = {{"name", r.spec.name},
                      {"view", observer::ViewName(r.spec.view)},
                      {"kind", observer::KindName(r.spec.kind)},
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
      comparisons_(config) {
  // A profile is a file beside the configuration: its contents, as the study began with them,
  // belong to the record.
  if (const std::string& name = config.GetString("display.profile"); !name.empty()) {
    const display::DisplayProfile profile = display::ReadDisplayProfile(name);
    display_profile_ = {{"name", profile.name}, {"file", profile.path}, {"toml", profile.text}};
  }
}

size_t StudyResults::AddPoint(size_t index, const SweepPoint& point, const StudyResult& result,
                              const ExamplePair& example, double seconds) {
  CheckFinite(result);
  const std::string name = PointDirectory(index);
  const fs::path pdir = dir_ / name;
  std::error_code ec;
  fs::create_directories(pdir, ec);
  if (ec) throw Error("cannot create '" + pdir.string() + "': " + ec.message());
  const std::string label = PointLabel(point);
  const std::string units = example.units;

  const int64_t roi = result.roi[0].size;
  auto as_images = [&](const Eigen::VectorXd& v, const std::string& file) {
    // Both ROIs' pixels, left then right, as a (2, roi, roi) array; one eye's as (roi, roi).
    const std::vector<double> values(v.data(), v.data() + v.size());
    std::vector<int64_t> shape = {roi, roi};
    if (v.size() == 2 * roi * roi) shape.insert(shape.begin(), 2);
    io::WriteNpy((dir_ / file).string(), values, shape);
    return file;
  };
  const int64_t cube = config_.GetInt("observer.volume_roi_size");
  auto input_images = [&](const ObserverResult& r, const Eigen::VectorXd& v,
                          const std::string& file) {
    if (r.spec.view != observer::View::kVolume) return as_images(v, file);
    const std::vector<double> values(v.data(), v.data() + v.size());
    io::WriteNpy((dir_ / file).string(), values, {cube, cube, cube});  // [z][y][x]
    return file;
  };
  const std::string mean_signal =
      as_images(result.diagnostics.mean_signal, name + "/mean_signal.npy");
  nlohmann::json observers = nlohmann::json::array();
  for (const ObserverResult& r : result.observers) {
    const std::string file = FileName(r.spec.name);
    const std::string absent = name + "/statistics_" + file + "_absent.npy";
    const std::string present = name + "/statistics_" + file + "_present.npy";
    io::WriteNpy((dir_ / absent).string(), r.statistics[0],
                 {static_cast<int64_t>(r.statistics[0].size())});
    io::WriteNpy((dir_ / present).string(), r.statistics[1],
                 {static_cast<int64_t>(r.statistics[1].size())});
    observers.push_back(ObserverJson(r));
    observers.back()["statistics"] = {{"absent", absent}, {"present", present}};
    // The template as images, where its inputs are pixels; the Hotelling observer's as before.
    if (r.spec.kind == observer::Kind::kHotelling && r.spec.view != observer::View::kVolume)
      observers.back()["template"] = as_images(r.template_w, name + "/template_" + file + ".npy");
    else
      observers.back()["template"] =
          input_images(r, r.input_template, name + "/template_" + file + ".npy");
    if (!r.channels.empty()) {
      // (J, roi, roi) on pixels, (J, s, s, s) for 3D channels, (J, s, s) per slice; the binocular
      // CHO's as (2, J D, roi, roi), left eye's then right eye's.
      // The shape from what the observer reads, not from the row count (a cube of 4^3 voxels
      // has as many rows as an 8 x 8 region).
      const int64_t rows = r.channels[0].rows(), j = r.channels[0].cols();
      const bool slices = r.spec.kind == observer::Kind::kMsChoA ||
                          r.spec.kind == observer::Kind::kMsChoB ||
                          r.spec.kind == observer::Kind::kMsChoC;
      std::vector<int64_t> shape = {j, roi, roi};
      if (r.spec.view == observer::View::kVolume)
        shape = slices ? std::vector<int64_t>{j, cube, cube}
                       : std::vector<int64_t>{j, cube, cube, cube};
      int64_t per_channel = 1;
      for (size_t k = 1; k < shape.size(); ++k) per_channel *= shape[k];
      STEREOBS_CHECK_EQ(per_channel, rows);
      if (r.channels.size() == 2) shape.insert(shape.begin(), 2);
      std::vector<double> values;
      for (const Eigen::MatrixXd& m : r.channels)
        for (int64_t c = 0; c < m.cols(); ++c)
          values.insert(values.end(), m.col(c).data(), m.col(c).data() + m.rows());
      const std::string channels = name + "/channels_" + file + ".npy";
      io::WriteNpy((dir_ / channels).string(), values, shape);
      observers.back()["channels"] = channels;
    }
    std::string row = std::to_string(index);
    for (const auto& [key, value] : point) {
      row += ',';
      row += CsvNumber(value);
    }
    row += ",\"" + label + "\"," + r.spec.name + "," + std::to_string(r.dimension);
    for (double v : {r.snr.snr, r.snr.snr_corrected, r.snr.ci_low, r.snr.ci_high,
                     r.held_out.estimate, r.held_out.ci_low, r.held_out.ci_high, r.auc.auc,
                     r.auc.ci_low, r.auc.ci_high, r.auc_from_snr}) {
      row += ',';
      row += CsvNumber(v);
    }
    row += std::string(",") + CorrectionName(r.snr_correction) + ",";
    if (r.efficiency_ideal) row += CsvNumber(*r.efficiency_ideal);
    row += ',';
    if (r.efficiency_held_out) row += CsvNumber(*r.efficiency_held_out);
    row += '\n';
    csv_rows_.push_back(std::move(row));
  }
  WriteTestStatistics(pdir, index, label, result);
  const Diagnostics& d = result.diagnostics;
  WriteMatrix(pdir / "covariance_left.npy", pdir / "covariance_left.png", d.left_covariance);
  WriteMatrix(pdir / "covariance_stereo.npy", pdir / "covariance_stereo.png", d.stereo_covariance);
  io::WriteStereoPngs((pdir / "example_").string(), example.shown.left, example.shown.right,
                      example.png_scale, example.png_offset);
  points_.push_back({{"index", index},
                     {"parameters", Parameters(point)},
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
                       {"volume_units", "gray level"},
                       {"pixel_mean", d.pixel_mean},
                       {"pixel_variance", d.pixel_variance},
                       {"pixel_units", units},
                       {"covariance_left", name + "/covariance_left.npy"},
                       {"covariance_stereo", name + "/covariance_stereo.npy"},
                       {"mean_signal", mean_signal},
                       {"clipped_voxels", d.clipped_voxels},
                       {"counted_voxels", d.counted_voxels},
                       {"clipped_fraction", ClippedFraction(d)},
                       {"clamped_pixels", d.clamped_pixels},
                       {"shown_pixels", d.shown_pixels}}},
                     {"example",
                      {{"left", name + "/example_left.png"},
                       {"right", name + "/example_right.png"},
                       {"side_by_side_cross", name + "/example_side_by_side_cross.png"},
                       {"side_by_side_parallel", name + "/example_side_by_side_parallel.png"},
                       {"anaglyph", name + "/example_anaglyph.png"},
                       {"png_scale", example.png_scale},
                       {"units", units}}}});
  if (const std::string w = PointWarning(point, result); !w.empty()) warnings_.push_back(w);
  if (!result.background_draws.empty()) {
    std::string csv = "class,index,draw\n";
    for (const std::string& line : result.background_draws) csv += line + "\n";
    io::WriteTextFile((pdir / "backgrounds.csv").string(), csv);
    points_.back()["background_draws"] = name + "/backgrounds.csv";
  }
  points_.back()["test_statistics"] = {{"csv", name + "/test_statistics.csv"},
                                       {"imrmc", name + "/test_statistics.imrmc"}};
  finished_.push_back(index);
  images_ += result.images;
  const size_t first = comparisons_.AddPoint(index, point, result);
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
  doc["comparisons"] = comparisons_.ToJson();
  doc["config"] = io::ConfigToJson(config_);
  doc["config_toml"] = config_.ToToml();
  if (!display_profile_.is_null()) doc["display_profile"] = display_profile_;
  // summary.csv first: results.json, the record of what is finished, never names more than
  // the files beside it hold.
  std::string csv = "point,";
  for (const Sweep& s : config_.sweeps()) csv += s.key + ",";
  csv += kCsvColumns;
  for (const std::string& row : csv_rows_) csv += row;
  io::WriteTextFile((dir_ / "summary.csv").string(), csv);
  io::WriteTextFile((dir_ / "comparisons.csv").string(), comparisons_.ToCsv());
  io::WriteJson((dir_ / "results.json").string(), doc);
}

}  // namespace stereobs::study
