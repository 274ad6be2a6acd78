#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "reader_analysis.h"
#include "stereobs/core/error.h"
#include "stereobs/io/atomic_file.h"
#include "stereobs/io/config_json.h"
#include "stereobs/io/output_directory.h"
#include "stereobs/readers/readings.h"
#include "stereobs/stats/mrmc.h"

namespace stereobs::app {

nlohmann::json Number(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

namespace {

nlohmann::json TestJson(const stats::MrmcTest& t, const stats::Readings& r, const char* name) {
  nlohmann::json differences = nlohmann::json::array();
  for (const stats::MrmcDifference& d : t.differences)
    differences.push_back({{"a", r.modalities[d.a]},
                           {"b", r.modalities[d.b]},
                           {"difference", d.estimate},
                           {"standard_error", d.standard_error},
                           {"ci", {d.ci_low, d.ci_high}},
                           {"df", Number(d.df)},
                           {"p_value", d.p_value}});
  return {{"statistic", name},
          {"value", t.statistic},
          {"df", {t.df1, Number(t.df2)}},
          {"p_value", t.p_value},
          {"differences", differences}};
}

}  // namespace

nlohmann::json MrmcJson(const stats::MrmcAnalysis& a, const stats::Readings& r,
                        const std::string& source) {
  nlohmann::json modalities = nlohmann::json::array();
  for (size_t m = 0; m < a.modality.size(); ++m) {
    nlohmann::json readers = nlohmann::json::object();
    for (size_t j = 0; j < r.readers.size(); ++j) readers[r.readers[j]] = a.auc[m][j];
    const stats::ModalityAuc& s = a.modality[m];
    modalities.push_back({{"modality", r.modalities[m]},
                          {"auc", s.auc},
                          {"standard_error", s.standard_error},
                          {"ci", {s.ci_low, s.ci_high}},
                          {"df", Number(s.df)},
                          {"readers", readers}});
  }
  nlohmann::json doc = {
      {"software", {{"name", "stereobs"}, {"version", STEREOBS_VERSION}}},
      {"readings", source},
      {"method",
       "Obuchowski-Rockette, Hillis denominator df, jackknife covariances, empirical AUC"},
      {"confidence", a.confidence},
      {"cases", {{"absent", a.absent}, {"present", a.present}}},
      {"readers", r.readers},
      {"modalities", modalities},
      {"variance_components",
       {{"var", a.var},
        {"cov1", a.cov1},
        {"cov2", a.cov2},
        {"cov3", a.cov3},
        {"var_reader", a.var_reader},
        {"var_treatment_reader", a.var_treatment_reader},
        {"ms_t", a.ms_t},
        {"ms_r", a.ms_r},
        {"ms_tr", a.ms_tr}}}};
  if (a.modality.size() > 1) {
    doc["random_readers_random_cases"] = TestJson(a.random, r, "F");
    doc["fixed_readers_random_cases"] = TestJson(a.fixed, r, "chi-square");
  }
  return doc;
}

std::string MrmcTable(const stats::MrmcAnalysis& a, const stats::Readings& r) {
  std::string out;
  char line[256];
  std::snprintf(line, sizeof line,
                "%zu readers, %lld absent + %lld present cases; empirical AUC, %.3g %% intervals\n"
                "%-16s %8s  %-22s %s\n",
                r.readers.size(), static_cast<long long>(a.absent),
                static_cast<long long>(a.present), 100 * a.confidence, "modality", "AUC",
                "interval (readers random)", "df");
  out += line;
  for (size_t m = 0; m < a.modality.size(); ++m) {
    const stats::ModalityAuc& s = a.modality[m];
    std::snprintf(line, sizeof line, "%-16s %8.5f  [%.5f, %.5f]       %.2f\n",
                  r.modalities[m].c_str(), s.auc, s.ci_low, s.ci_high, s.df);
    out += line;
  }
  if (a.modality.size() < 2) return out;
  std::snprintf(line, sizeof line,
                "readers and cases random: F = %.3f on (%g, %.2f) df, p = %.4g\n"
                "readers fixed, cases random: chi-square = %.3f on %g df, p = %.4g\n",
                a.random.statistic, a.random.df1, a.random.df2, a.random.p_value, a.fixed.statistic,
                a.fixed.df1, a.fixed.p_value);
  out += line;
  for (size_t k = 0; k < a.random.differences.size(); ++k) {
    const stats::MrmcDifference &d = a.random.differences[k], &f = a.fixed.differences[k];
    std::snprintf(line, sizeof line,
                  "  %s - %s: %+.5f, readers random [%+.5f, %+.5f] (p = %.4g), readers fixed "
                  "[%+.5f, %+.5f] (p = %.4g)\n",
                  r.modalities[d.a].c_str(), r.modalities[d.b].c_str(), d.estimate, d.ci_low,
                  d.ci_high, d.p_value, f.ci_low, f.ci_high, f.p_value);
    out += line;
  }
  std::snprintf(line, sizeof line,
                "covariances: Var %.4g, Cov1 %.4g, Cov2 %.4g, Cov3 %.4g; reader variance %.4g, "
                "modality x reader %.4g\n",
                a.var, a.cov1, a.cov2, a.cov3, a.var_reader, a.var_treatment_reader);
  out += line;
  return out;
}

namespace {

struct MrmcOptions {
  std::string readings, out, csv, imrmc;
  bool force = false;
  double confidence = 0.95;
};

void Export(const stats::Readings& r, const std::string& csv, const std::string& imrmc,
            const std::string& source) {
  if (!csv.empty()) io::WriteTextFile(csv, stats::ReadingsCsv(r));
  if (!imrmc.empty())
    io::WriteTextFile(
        imrmc, stats::ReadingsImrmc(r, "stereobs " STEREOBS_VERSION ": the readings of " + source));
}

// A reader study directory: the readers beside the model observers (reader_analysis.h); the
// export holds the readers' ratings (2AFC: none, the trials are no ROC data).
void AnalyzeStudyDirectory(const MrmcOptions& o) {
  const readers::StudyReadings r = readers::ReadStudyReadings(o.readings);
  const ReaderAnalysis a = AnalyzeReaderStudy(r, o.confidence, o.readings);
  std::fputs(a.console.c_str(), stdout);
  if (r.task == readers::ReaderTask::kRating) {
    Export(r.readers, o.csv, o.imrmc, o.readings);
  } else if (!o.csv.empty() || !o.imrmc.empty()) {
    throw Error("--csv and --imrmc export ratings; a 2AFC study has choices, in mrmc.json");
  }
  if (o.out.empty()) return;
  io::OutputDirectory out = io::OutputDirectory::Open(o.out, o.force);
  io::WriteJson((out.path() / "mrmc.json").string(), a.doc);
  io::WriteTextFile((out.path() / "report.html").string(), a.html);
  out.Commit();
  std::printf("analysis in %s (mrmc.json, report.html)\n", out.final_path().c_str());
}

}  // namespace

// stereobs mrmc READINGS: multi-reader multi-case analysis of empirical AUCs (stats/mrmc.h,
// docs/mrmc.md), of readings as CSV (reader,modality,case,truth,rating), iMRMC input or a
// reader study directory.
void AddMrmcCommand(CLI::App& app) {
  using Options = MrmcOptions;
  auto o = std::make_shared<Options>();
  CLI::App* command = app.add_subcommand(
      "mrmc",
      "Multi-reader multi-case analysis of readers' ratings (Obuchowski-Rockette with Hillis's "
      "df): each modality's AUC and the test of their difference, readers random or fixed");
  command
      ->add_option("readings", o->readings,
                   "A CSV reader,modality,case,truth,rating, an iMRMC file (a study's "
                   "points/NNN/test_statistics.imrmc), or a reader study directory (its "
                   "readers' journals beside the model observers)")
      ->required();
  command->add_option("--out", o->out,
                      "Write DIR/mrmc.json (and, for a reader study, DIR/report.html)");
  command->add_flag("--force", o->force, "Replace DIR if it holds an analysis");
  command->add_option("--csv", o->csv,
                      "Also write the readings to this file as reader,modality,case,truth,rating");
  command->add_option("--imrmc", o->imrmc, "Also write the readings to this file as iMRMC input");
  command->add_option("--confidence", o->confidence, "Of the intervals (default 0.95)")
      ->check(CLI::Range(0.5, 0.9999));
  command->final_callback([o] {
    if (readers::IsReaderStudy(o->readings)) return AnalyzeStudyDirectory(*o);
    const stats::Readings r = stats::ReadReadings(o->readings);
    const stats::MrmcAnalysis a = stats::AnalyzeMrmc(r, o->confidence);
    std::fputs(MrmcTable(a, r).c_str(), stdout);
    Export(r, o->csv, o->imrmc, o->readings);
    if (o->out.empty()) return;
    io::OutputDirectory out = io::OutputDirectory::Open(o->out, o->force);
    io::WriteJson((out.path() / "mrmc.json").string(), MrmcJson(a, r, o->readings));
    out.Commit();
    std::printf("analysis in %s\n", (out.final_path() / "mrmc.json").c_str());
  });
}

}  // namespace stereobs::app
