#include "reader_analysis.h"

#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <cstdio>
#include <map>

#include "stereobs/core/error.h"
#include "stereobs/stats/human_model.h"
#include "stereobs/stats/mrmc.h"
#include "stereobs/stats/snr.h"

namespace stereobs::app {

namespace {

using nlohmann::json;
constexpr int64_t kResamples = 2000;
constexpr uint64_t kSeed = 1;

std::string Fmt(double v, int digits = 3) {
  if (!std::isfinite(v)) return v > 0 ? "inf" : (v < 0 ? "-inf" : "n/a");
  if (std::fabs(v) < 0.5 * std::pow(10.0, -digits)) v = 0;  // no "-0.000"
  char s[48];
  std::snprintf(s, sizeof s, "%.*f", digits, v);
  return s;
}

std::string Escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '<')
      out += "&lt;";
    else if (c == '>')
      out += "&gt;";
    else if (c == '&')
      out += "&amp;";
    else if (c == '"')
      out += "&quot;";
    else
      out += c;
  }
  return out;
}

struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::string Html(const std::string& caption) const {
    std::string h = "<table><caption>" + Escape(caption) + "</caption><tr>";
    for (const std::string& c : header) h += "<th>" + Escape(c) + "</th>";
    h += "</tr>\n";
    for (const auto& row : rows) {
      h += "<tr>";
      for (const std::string& c : row) h += "<td>" + Escape(c) + "</td>";
      h += "</tr>\n";
    }
    return h + "</table>\n";
  }
  std::string Text() const {
    std::vector<size_t> w(header.size());
    for (size_t i = 0; i < header.size(); ++i) w[i] = header[i].size();
    for (const auto& row : rows)
      for (size_t i = 0; i < row.size(); ++i) w[i] = std::max(w[i], row[i].size());
    auto line = [&](const std::vector<std::string>& cells) {
      std::string s;
      for (size_t i = 0; i < cells.size(); ++i)
        s += cells[i] + std::string(w[i] - cells[i].size() + 2, ' ');
      while (!s.empty() && s.back() == ' ') s.pop_back();
      return s + "\n";
    };
    std::string t = line(header);
    for (const auto& row : rows) t += line(row);
    return t;
  }
};

std::string Interval(double lo, double hi) { return "[" + Fmt(lo) + ", " + Fmt(hi) + "]"; }

// Present and absent ratings of one reader.
void Split(const std::vector<double>& ratings, const std::vector<int>& truth,
           std::vector<double>& present, std::vector<double>& absent) {
  for (size_t i = 0; i < ratings.size(); ++i) (truth[i] ? present : absent).push_back(ratings[i]);
}

// The readers' mean figure per modality with its interval: from the OR analysis (rating, 2 or
// more readers), or across readers (t), or of the one reader.
struct Target {
  double value = 0, low = 0, high = 0;
  std::string how;
};

}  // namespace

ReaderAnalysis AnalyzeReaderStudy(const readers::StudyReadings& r, double confidence,
                                  const std::string& source) {
  ReaderAnalysis out;
  const bool two_afc = r.task == readers::ReaderTask::kTwoAfc;
  const stats::Readings& h = r.readers;
  const std::vector<std::string>& modalities = h.modalities;
  json doc = {{"software", {{"name", "stereobs"}, {"version", STEREOBS_VERSION}}},
              {"readings", source},
              {"task", two_afc ? "2afc" : "rating"},
              {"confidence", confidence},
              {"readers", h.readers},
              {"incomplete_readers", r.incomplete},
              {"modalities", modalities}};
  std::string console, html;
  if (!r.incomplete.empty()) {
    console += "left out (incomplete): ";
    for (size_t i = 0; i < r.incomplete.size(); ++i) console += (i ? "; " : "") + r.incomplete[i];
    console += "\n";
  }
  if (h.readers.empty())
    throw Error("reader study '" + source + "': no reader has answered every test case yet" +
                (r.incomplete.empty() ? std::string() : " (" + r.incomplete[0] + ")"));

  // Each reader's and each model's figure per modality: AUC (with DeLong's interval) or PC
  // (with the exact interval).
  Table figures;
  figures.header = {"reader", "modality", two_afc ? "PC" : "AUC", "interval", "d'"};
  std::map<std::string, std::vector<double>> figure_of;  // modality -> readers' figures
  json readers_json = json::array();
  auto add_reader = [&](const std::string& name, const std::string& modality,
                        const std::vector<double>& ratings, bool model) {
    json e = {{"reader", name}, {"modality", modality}, {"model", model}};
    double value, lo, hi, d;
    if (two_afc) {
      double sum = 0;
      for (double v : ratings) sum += v;
      const stats::TwoAfc f =
          stats::TwoAfcFigures(std::llround(sum), static_cast<int64_t>(ratings.size()), confidence);
      value = sum / static_cast<double>(ratings.size()), lo = f.ci_low, hi = f.ci_high;
      d = stats::DPrime(value);
      e["pc"] = value;
      e["correct"] = sum;
      e["trials"] = ratings.size();
      e["ci"] = {lo, hi};
      e["d_prime"] = Number(d);
      e["d_prime_ci"] = {Number(f.d_low), Number(f.d_high)};
    } else {
      std::vector<double> present, absent;
      Split(ratings, h.truth, present, absent);
      const stats::AucEstimate a = stats::EstimateAuc(present, absent, confidence);
      value = a.auc, lo = a.ci_low, hi = a.ci_high, d = stats::DPrime(value);
      e["auc"] = value;
      e["ci"] = {lo, hi};
      e["d_prime"] = Number(d);
    }
    readers_json.push_back(e);
    if (!model) figure_of[modality].push_back(value);
    figures.rows.push_back(
        {(model ? "model " : "") + name, modality, Fmt(value), Interval(lo, hi), Fmt(d)});
  };
  for (size_t m = 0; m < modalities.size(); ++m)
    for (size_t j = 0; j < h.readers.size(); ++j)
      add_reader(h.readers[j], modalities[m], h.rating[m][j], false);
  for (const auto& [name, by_modality] : r.model_ratings)
    for (const std::string& m : modalities)
      if (by_modality.count(m)) add_reader(name, m, by_modality.at(m), true);
  doc["figures"] = readers_json;
  console += std::string("each reader, ") +
             (two_afc ? "2AFC proportion correct (exact " : "empirical AUC (DeLong ") +
             Fmt(100 * confidence, 0) + " % intervals); models are the study's observers:\n" +
             figures.Text();
  html += figures.Html(two_afc ? "Proportion correct of each reader and model observer"
                               : "AUC of each reader and model observer");

  // The readers' mean per modality, the calibration's target.
  std::map<std::string, Target> targets;
  if (!two_afc && h.readers.size() >= 2) {
    const stats::MrmcAnalysis a = stats::AnalyzeMrmc(h, confidence);
    doc["readers_mrmc"] = MrmcJson(a, h, source);
    console += "\nreaders, Obuchowski-Rockette:\n" + MrmcTable(a, h);
    Table t;
    t.header = {"modality", "mean AUC", "interval (readers and cases random)", "df"};
    for (size_t m = 0; m < modalities.size(); ++m) {
      const stats::ModalityAuc& s = a.modality[m];
      targets[modalities[m]] = {s.auc, s.ci_low, s.ci_high, "Obuchowski-Rockette, readers random"};
      t.rows.push_back({modalities[m], Fmt(s.auc, 4), Interval(s.ci_low, s.ci_high), Fmt(s.df, 2)});
    }
    html += t.Html("Readers' mean AUC (Obuchowski-Rockette, Hillis df)");
    if (modalities.size() > 1) {
      Table d;
      d.header = {"difference", "estimate", "interval", "p (readers random)", "p (readers fixed)"};
      for (size_t k = 0; k < a.random.differences.size(); ++k) {
        const stats::MrmcDifference &x = a.random.differences[k], &f = a.fixed.differences[k];
        d.rows.push_back({modalities[x.a] + " - " + modalities[x.b], Fmt(x.estimate, 4),
                          Interval(x.ci_low, x.ci_high), Fmt(x.p_value, 4), Fmt(f.p_value, 4)});
      }
      html += d.Html("Differences between modalities, F = " + Fmt(a.random.statistic) + " on (" +
                     Fmt(a.random.df1, 0) + ", " + Fmt(a.random.df2, 2) + ") df");
    }
  } else {
    for (const std::string& m : modalities) {
      const std::vector<double>& v = figure_of[m];
      Target t;
      t.value = 0;
      for (double x : v) t.value += x / static_cast<double>(v.size());
      if (v.size() >= 2) {
        double var = 0;
        for (double x : v) var += (x - t.value) * (x - t.value) / static_cast<double>(v.size() - 1);
        const double half =
            boost::math::quantile(boost::math::students_t(static_cast<double>(v.size() - 1)),
                                  0.5 + confidence / 2) *
            std::sqrt(var / static_cast<double>(v.size()));
        t.low = t.value - half, t.high = t.value + half;
        t.how = "mean over readers, t interval (readers random, cases fixed)";
      } else {
        // One reader: that reader's own interval (the first row of this modality).
        for (const json& e : readers_json)
          if (e["modality"] == m && !e["model"].get<bool>()) {
            t.low = e["ci"][0], t.high = e["ci"][1];
            break;
          }
        t.how = "the one reader's interval";
      }
      targets[m] = t;
    }
    if (!two_afc)
      console += "\n(the Obuchowski-Rockette analysis needs 2 or more complete readers)\n";
  }

  // Each reader's efficiency against each model observer of the same modality.
  Table eff;
  eff.header = {"reader", "model", "modality", "efficiency", "interval"};
  json eff_json = json::array();
  for (size_t m = 0; m < modalities.size(); ++m)
    for (size_t j = 0; j < h.readers.size(); ++j)
      for (const auto& [name, by_modality] : r.model_ratings) {
        if (!by_modality.count(modalities[m])) continue;
        const std::vector<double>& model = by_modality.at(modalities[m]);
        json e = {{"reader", h.readers[j]}, {"model", name}, {"modality", modalities[m]}};
        try {
          const stats::Efficiency x =
              two_afc
                  ? stats::TwoAfcEfficiency(h.rating[m][j], model, confidence, kResamples, kSeed)
                  : stats::RatingEfficiency(h.rating[m][j], model, h.truth, confidence, kResamples,
                                            kSeed);
          e["efficiency"] = Number(x.value);
          e["ci"] = {Number(x.ci_low), Number(x.ci_high)};
          e["reader_d_prime"] = Number(x.reader_d);
          e["model_d_prime"] = Number(x.model_d);
          e["resamples"] = x.resamples;
          eff.rows.push_back(
              {h.readers[j], name, modalities[m], Fmt(x.value), Interval(x.ci_low, x.ci_high)});
        } catch (const Error& err) {
          e["efficiency"] = nullptr;
          e["why"] = err.what();
          eff.rows.push_back({h.readers[j], name, modalities[m], "n/a", err.what()});
        }
        eff_json.push_back(e);
      }
  doc["efficiency"] = eff_json;
  console += "\nefficiency (d'_reader / d'_model)^2, case bootstrap:\n" + eff.Text();
  html += eff.Html(
      "Each reader's efficiency against each model observer, (d'_reader / "
      "d'_model)^2, " +
      std::to_string(kResamples) + " paired case resamples");

  // The CHO's internal noise that matches the readers.
  Table cal;
  cal.header = {"observer",       "readers' mean", "interval",
                "internal noise", "interval",      "AUC without noise"};
  json cal_json = json::array();
  for (const readers::CalibrationModel& c : r.calibration) {
    if (!targets.count(c.modality)) continue;
    const Target& t = targets.at(c.modality);
    const stats::InternalNoiseFit fit =
        stats::CalibrateInternalNoise(c.covariance, c.mean_difference, t.value, t.low, t.high);
    cal_json.push_back({{"observer", c.observer},
                        {"modality", c.modality},
                        {"target", t.value},
                        {"target_ci", {t.low, t.high}},
                        {"target_from", t.how},
                        {"internal_noise", Number(fit.eps)},
                        {"ci", {Number(fit.eps_low), Number(fit.eps_high)}},
                        {"auc_without_noise", fit.auc_without_noise},
                        {"readers_at_or_above_the_observer", fit.at_ceiling},
                        {"study_internal_noise", c.internal_noise}});
    cal.rows.push_back({c.observer, Fmt(t.value), Interval(t.low, t.high), Fmt(fit.eps),
                        Interval(fit.eps_low, fit.eps_high), Fmt(fit.auc_without_noise)});
  }
  doc["calibration"] = cal_json;
  if (!cal.rows.empty()) {
    console +=
        "\ninternal noise (observer.internal_noise) at which the CHO matches the readers:\n" +
        cal.Text();
    html += cal.Html("Internal noise at which each CHO's AUC equals the readers' mean");
  }

  out.doc = std::move(doc);
  out.console = std::move(console);
  out.html =
      "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>stereobs "
      "reader study analysis</title><style>body{font:14px sans-serif;margin:20px;max-width:"
      "1100px}table{border-collapse:collapse;margin:14px 0}td,th{border:1px solid #ccc;"
      "padding:3px 8px;text-align:left}caption{text-align:left;font-weight:bold;"
      "padding:4px 0}</style></head><body>\n<h1>Reader study analysis</h1>\n<p>" +
      Escape(source) + ": " + std::to_string(h.readers.size()) + " readers, " +
      std::to_string(h.cases.size()) + (two_afc ? " trials" : " cases") + ", " +
      Fmt(100 * confidence, 0) + " % intervals. See docs/readers.md for how to read it.</p>\n" +
      html + "</body></html>\n";
  return out;
}

}  // namespace stereobs::app
