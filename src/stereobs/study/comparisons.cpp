#include "stereobs/study/comparisons.h"

#include "stereobs/study/detection.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "stereobs/core/error.h"
#include "stereobs/observer/observer_config.h"
#include "stereobs/study/results.h"

namespace stereobs::study {
namespace {

stats::TestStatistics Of(const std::array<std::vector<double>, 2>& s) { return {&s[1], &s[0]}; }

std::string Trim(const std::string& s) {
  const size_t b = s.find_first_not_of(" \t"), e = s.find_last_not_of(" \t");
  return b == std::string::npos ? "" : s.substr(b, e - b + 1);
}

bool SameValue(double a, double b) {
  return std::fabs(a - b) <= 1e-9 * std::max(1.0, std::fabs(a));
}

// FNV-1a: a portable hash, for the seeds of the study's two sets of resamples.
uint64_t Mix(uint64_t h, const std::string& s) {
  for (unsigned char c : s) h = (h ^ c) * 0x100000001b3ull;
  return (h ^ 0xff) * 0x100000001b3ull;
}

nlohmann::json DifferenceJson(const stats::Difference& d, double p_holm, bool with_p) {
  nlohmann::json j = {{"estimate", d.estimate},
                      {"ci", {d.ci_low, d.ci_high}},
                      {"standard_error", d.standard_error},
                      {"confidence", d.confidence},
                      {"paired", d.paired}};
  if (with_p) j["p_value"] = d.p_value, j["p_holm"] = p_holm;
  return j;
}

std::string Interval(const stats::Difference& d, const char* format) {
  char b[128];
  std::snprintf(b, sizeof b, format, d.estimate, d.ci_low, d.ci_high);
  return b;
}

}  // namespace

void AddCompareKeys(Schema& s) {
  s.String("compare.reference", "",
           "The sweep point every other point is compared with, by its parameters "
           "(\"display.crosstalk = 0.2\"); empty: the first point");
  s.Int("compare.resamples", 2000,
        "Bootstrap resamples of the test images for the intervals of SNR differences and ratios")
      .AtLeast(100)
      .AtMost(100000);
}

bool KeepsImagesPaired(const std::string& key) {
  if (key == "observer.train_fraction" || key == "observer.resubstitution") return false;
  for (const char* table : {"camera.", "render.", "transfer.", "display.", "observer.", "compare."})
    if (key.rfind(table, 0) == 0) return true;
  return false;
}

StudyComparisons::StudyComparisons(const Config& c)
    : points_(c.SweepPoints()),
      confidence_(observer::ReadObserverSettings(c).confidence),
      resamples_(static_cast<int>(c.GetInt("compare.resamples"))),
      seed_(static_cast<uint64_t>(c.GetInt("study.seed"))) {
  const std::string& text = c.GetString("compare.reference");
  if (Trim(text).empty()) return;
  SweepPoint wanted;
  size_t start = 0;
  while (start <= text.size()) {
    const size_t comma = std::min(text.find(',', start), text.size());
    const std::string part = text.substr(start, comma - start);
    const size_t eq = part.find('=');
    const std::string key = Trim(part.substr(0, eq));
    const std::string value = eq == std::string::npos ? "" : Trim(part.substr(eq + 1));
    char* end = nullptr;
    const double v = std::strtod(value.c_str(), &end);
    if (key.empty() || value.empty() || *end != '\0' || !std::isfinite(v))
      c.Fail("compare.reference",
             "name the reference point as \"key = value, key = value\" with swept keys");
    bool swept = false;
    for (const Sweep& sw : c.sweeps()) swept = swept || sw.key == key;
    if (!swept) c.Fail("compare.reference", "'" + key + "' is not a swept key");
    wanted.emplace_back(key, v);
    start = comma + 1;
  }
  for (size_t k = 0; k < points_.size(); ++k) {
    bool all = true;
    for (const auto& [key, value] : wanted) {
      bool match = false;
      for (const auto& [pk, pv] : points_[k]) match = match || (pk == key && SameValue(pv, value));
      all = all && match;
    }
    if (all) {
      reference_ = k;
      return;
    }
  }
  std::string labels;
  for (const SweepPoint& p : points_) labels += (labels.empty() ? "" : "; ") + PointLabel(p);
  c.Fail("compare.reference", "no sweep point has these values; the points are: " + labels);
}

uint64_t StudyComparisons::MemoryNeeded(const Config& c) {
  return 2 * static_cast<uint64_t>(c.GetInt("compare.resamples")) * 2 *
         static_cast<uint64_t>(c.GetInt("study.images_per_class")) * sizeof(uint32_t);
}

const stats::Resamples& StudyComparisons::ResamplesFor(size_t n1, size_t n0, int set) {
  const std::array<size_t, 3> key{n1, n0, static_cast<size_t>(set)};
  auto it = resamples_cache_.find(key);
  if (it == resamples_cache_.end()) {
    const uint64_t seed = Mix(0xcbf29ce484222325ull ^ seed_, set ? "independent" : "paired");
    it = resamples_cache_
             .emplace(key, stats::DrawResamples(static_cast<int64_t>(n1), static_cast<int64_t>(n0),
                                                resamples_, seed))
             .first;
  }
  return it->second;
}

size_t StudyComparisons::AddPoint(size_t index, const SweepPoint& point,
                                  const PointRecord& record) {
  return AddPoint(index, point, dynamic_cast<const DetectionRecord&>(record).result());
}

size_t StudyComparisons::AddPoint(size_t index, const SweepPoint& point,
                                  const StudyResult& result) {
  const size_t first = comparisons_.size();
  Finished f{point, {}, {}};
  for (const ObserverResult& r : result.observers) {
    f.statistics.emplace_back(r.spec.name, r.statistics);
    f.bootstrap.push_back(stats::BootstrapSnr(
        Of(r.statistics), ResamplesFor(r.statistics[1].size(), r.statistics[0].size(), 0)));
  }
  auto find = [&](const std::string& name) -> std::optional<size_t> {
    for (size_t o = 0; o < f.statistics.size(); ++o)
      if (f.statistics[o].first == name) return o;
    return std::nullopt;
  };
  auto stats_of = [&](size_t o) { return Of(f.statistics[o].second); };
  auto snr_of = [&](size_t o) {
    return stats::StatisticSnr(f.statistics[o].second[1], f.statistics[o].second[0]);
  };
  // A difference or a ratio of two observers' held-out SNRs on the same resamples.
  auto combine = [&](size_t a, size_t b, bool ratio, int power) {
    std::vector<double> values(f.bootstrap[a].size());
    for (size_t k = 0; k < values.size(); ++k)
      values[k] = ratio ? std::pow(f.bootstrap[a][k] / f.bootstrap[b][k], power)
                        : f.bootstrap[a][k] - f.bootstrap[b][k];
    const double estimate = ratio ? std::pow(snr_of(a) / snr_of(b), power) : snr_of(a) - snr_of(b);
    return stats::FromBootstrap(estimate, std::move(values), ratio ? 1.0 : 0.0, confidence_, true);
  };
  // Observers of one point see the same images: always paired.
  for (const char* kind : {"hotelling", "cho"}) {
    const std::string stereo = std::string(kind) + ":stereo";
    const auto s = find(stereo);
    if (!s) continue;
    for (const char* eye : {":left", ":right"}) {
      const std::string other = std::string(kind) + eye;
      const auto o = find(other);
      if (!o) continue;
      Comparison c;
      c.kind = Comparison::Kind::kObservers;
      c.point = c.other_point = index;
      c.observer = stereo;
      c.other_observer = other;
      c.auc = stats::AucDifference(stats_of(*s), stats_of(*o), true, confidence_);
      c.snr = combine(*s, *o, false, 1);
      c.gain = combine(*s, *o, true, 1);
      comparisons_.push_back(std::move(c));
    }
  }
  if (const auto volume = find("hotelling:volume")) {
    for (size_t o = 0; o < f.statistics.size(); ++o) {
      if (o == *volume) continue;
      Comparison c;
      c.kind = Comparison::Kind::kObservers;
      c.point = c.other_point = index;
      c.observer = f.statistics[o].first;
      c.other_observer = "hotelling:volume";
      c.efficiency = combine(o, *volume, true, 2);
      comparisons_.push_back(std::move(c));
    }
  }
  if (index == reference_) {
    reference_point_ = std::move(f);
    for (const auto& [k, waiting] : waiting_) CompareWithReference(k, waiting);
    waiting_.clear();
  } else if (reference_point_) {
    CompareWithReference(index, f);
  } else {
    waiting_.emplace(index, std::move(f));
  }
  return first;
}

void StudyComparisons::CompareWithReference(size_t index, const Finished& f) {
  const Finished& ref = *reference_point_;
  std::string unpaired;
  for (size_t i = 0; i < f.point.size() && unpaired.empty(); ++i)
    if (!SameValue(f.point[i].second, ref.point[i].second) && !KeepsImagesPaired(f.point[i].first))
      unpaired = f.point[i].first;
  for (size_t o = 0; o < f.statistics.size(); ++o) {
    const auto& [name, s] = f.statistics[o];
    const auto& r = ref.statistics[o].second;
    const bool paired =
        unpaired.empty() && s[0].size() == r[0].size() && s[1].size() == r[1].size();
    Comparison c;
    c.kind = Comparison::Kind::kPoints;
    c.point = index;
    c.other_point = reference_;
    c.observer = c.other_observer = name;
    c.unpaired_because = unpaired;
    c.identical = paired && s == r;
    c.auc = stats::AucDifference(Of(s), Of(r), paired, confidence_);
    // Paired: both on the shared resamples. Unpaired: this point on the independent set.
    std::vector<double> values =
        paired ? f.bootstrap[o]
               : stats::BootstrapSnr(Of(s), ResamplesFor(s[1].size(), s[0].size(), 1));
    const std::vector<double>& reference = ref.bootstrap[o];
    for (size_t k = 0; k < values.size(); ++k) values[k] -= reference[k];
    c.snr = stats::FromBootstrap(stats::StatisticSnr(s[1], s[0]) - stats::StatisticSnr(r[1], r[0]),
                                 std::move(values), 0.0, confidence_, paired);
    comparisons_.push_back(std::move(c));
  }
}

std::vector<StudyComparisons::Adjusted> StudyComparisons::AdjustedPValues(size_t* family) const {
  std::vector<double> p;
  std::vector<double*> where;
  std::vector<Adjusted> adjusted(comparisons_.size());
  for (size_t k = 0; k < comparisons_.size(); ++k) {
    const Comparison& c = comparisons_[k];
    if (c.identical) continue;
    if (c.auc) p.push_back(c.auc->p_value), where.push_back(&adjusted[k].auc);
    if (c.snr) p.push_back(c.snr->p_value), where.push_back(&adjusted[k].snr);
  }
  const std::vector<double> holm = stats::HolmAdjusted(p);
  for (size_t i = 0; i < holm.size(); ++i) *where[i] = holm[i];
  if (family) *family = holm.size();
  return adjusted;
}

nlohmann::json StudyComparisons::ToJson() const {
  size_t family = 0;
  const std::vector<Adjusted> holm = AdjustedPValues(&family);
  nlohmann::json points = nlohmann::json::array(), observers = nlohmann::json::array();
  for (size_t k = 0; k < comparisons_.size(); ++k) {
    const Comparison& c = comparisons_[k];
    nlohmann::json j;
    auto add = [&](const char* name, const std::optional<stats::Difference>& d, double p_holm,
                   bool with_p) {
      if (d) j[name] = DifferenceJson(*d, p_holm, with_p);
    };
    add("auc_difference", c.auc, holm[k].auc, true);
    add("snr_difference", c.snr, holm[k].snr, true);
    add("snr_ratio", c.gain, holm[k].snr, true);
    add("held_out_efficiency_vs_volume", c.efficiency, 1.0, false);
    if (c.identical) j["identical_statistics"] = true;
    if (c.kind == Comparison::Kind::kPoints) {
      j["point"] = c.point;
      j["reference"] = c.other_point;
      j["label"] = PointLabel(points_[c.point]);
      j["reference_label"] = PointLabel(points_[c.other_point]);
      j["observer"] = c.observer;
      j["paired"] = c.unpaired_because.empty() && c.auc->paired;
      if (!c.unpaired_because.empty())
        j["unpaired_because"] = c.unpaired_because + " changes the images";
      points.push_back(std::move(j));
    } else {
      j["point"] = c.point;
      j["observer"] = c.observer;
      j["against"] = c.other_observer;
      observers.push_back(std::move(j));
    }
  }
  return {
      {"reference", {{"point", reference_}, {"label", PointLabel(points_[reference_])}}},
      {"between_points", points},
      {"between_observers", observers},
      {"multiple_testing",
       "Holm's step-down adjustment over the " + std::to_string(family) +
           " hypotheses of this study (p_holm): each comparison's AUC difference and SNR "
           "difference, the SNR ratio sharing its difference's; comparisons whose two sides have "
           "the same test statistics are no test (p_holm = 1)"},
      {"hypotheses", family},
      {"method",
       "AUC differences: DeLong's variance for correlated ROC curves when paired; SNR "
       "differences and ratios: a bootstrap over test image indices, stratified by class, with "
       "the same resamples for both when paired (docs/observers.md)"}};
}

std::string StudyComparisons::ToCsv() const {
  const std::vector<Adjusted> holm = AdjustedPValues();
  std::string csv =
      "kind,point,against_point,observer,against_observer,measure,estimate,ci_low,ci_high,"
      "p_value,p_holm,paired\n";
  for (size_t k = 0; k < comparisons_.size(); ++k) {
    const Comparison& c = comparisons_[k];
    const std::string kind = c.kind == Comparison::Kind::kPoints ? "points" : "observers";
    auto row = [&](const char* measure, const std::optional<stats::Difference>& d, double p_holm,
                   bool with_p) {
      if (!d) return;
      csv += kind + "," + std::to_string(c.point) + "," + std::to_string(c.other_point) + "," +
             c.observer + "," + c.other_observer + "," + measure + "," + CsvNumber(d->estimate) +
             "," + CsvNumber(d->ci_low) + "," + CsvNumber(d->ci_high) + "," +
             (with_p ? CsvNumber(d->p_value) + "," + CsvNumber(p_holm) : std::string(",")) + "," +
             (d->paired ? "true" : "false") + "\n";
    };
    row("auc_difference", c.auc, holm[k].auc, true);
    row("held_out_snr_difference", c.snr, holm[k].snr, true);
    row("held_out_snr_ratio", c.gain, holm[k].snr, true);
    row("held_out_efficiency_vs_volume", c.efficiency, 1.0, false);
  }
  return csv;
}

std::string StudyComparisons::Format(size_t first) const {
  std::string out;
  std::string efficiencies;
  for (size_t k = first; k < comparisons_.size(); ++k) {
    const Comparison& c = comparisons_[k];
    if (c.efficiency) {
      efficiencies += "  " + c.observer + " " + Interval(*c.efficiency, "%.3f [%.3f, %.3f]") + "\n";
      continue;
    }
    std::string line;
    if (c.kind == Comparison::Kind::kPoints) {
      const std::string label = PointLabel(points_[c.point]);
      line = "  " + label + " vs " + PointLabel(points_[c.other_point]) + ", " + c.observer;
    } else {
      line = "  " + c.observer + " vs " + c.other_observer;
    }
    line += ": AUC difference " + Interval(*c.auc, "%+.4f [%+.4f, %+.4f]") +
            ", held-out SNR difference " + Interval(*c.snr, "%+.3f [%+.3f, %+.3f]");
    if (c.gain) line += ", SNR ratio " + Interval(*c.gain, "%.3f [%.3f, %.3f]");
    if (!c.auc->paired) line += " (unpaired: " + c.unpaired_because + " changes the images)";
    out += line + "\n";
  }
  if (!efficiencies.empty())
    out +=
        "held-out efficiency relative to hotelling:volume, (SNR_held-out / SNR_held-out of "
        "hotelling:volume)^2:\n" +
        efficiencies;
  return out.empty() ? out
                     : "comparisons (" + std::to_string(static_cast<int>(confidence_ * 100)) +
                           " % intervals, paired unless said):\n" + out;
}

}  // namespace stereobs::study
