#include "stereobs/stats/mrmc.h"

#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/distributions/fisher_f.hpp>
#include <boost/math/distributions/normal.hpp>
#include <boost/math/distributions/students_t.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>

#include "stereobs/core/error.h"
#include "stereobs/core/files.h"

namespace stereobs::stats {
namespace {

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) {
    const size_t a = field.find_first_not_of(" \t\r"), b = field.find_last_not_of(" \t\r");
    out.push_back(a == std::string::npos ? "" : field.substr(a, b - a + 1));
  }
  return out;
}

// Index of `name` in `names`, added when new.
size_t IndexOf(std::vector<std::string>& names, std::map<std::string, size_t>& at,
               const std::string& name) {
  const auto [it, added] = at.emplace(name, names.size());
  if (added) names.push_back(name);
  return it->second;
}

struct Reading {
  std::string reader, modality, kase;
  double rating;
  size_t line;
};

double Number(const std::string& text, const std::string& where) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !std::isfinite(v))
    throw Error(where + ": '" + text + "' is not a finite number");
  return v;
}

Readings Assemble(const std::vector<Reading>& readings, const std::map<std::string, int>& truth,
                  const std::string& what) {
  Readings r;
  std::map<std::string, size_t> mi, ri, ci;
  for (const Reading& x : readings) {
    IndexOf(r.modalities, mi, x.modality);
    IndexOf(r.readers, ri, x.reader);
    if (!truth.count(x.kase))
      throw Error(what + ", line " + std::to_string(x.line) + ": case '" + x.kase +
                  "' has no truth");
    if (!ci.count(x.kase)) {
      IndexOf(r.cases, ci, x.kase);
      r.truth.push_back(truth.at(x.kase));
    }
  }
  if (r.readers.empty()) throw Error(what + " holds no readings");
  const double missing = std::numeric_limits<double>::quiet_NaN();
  r.rating.assign(r.modalities.size(),
                  std::vector<std::vector<double>>(r.readers.size(),
                                                   std::vector<double>(r.cases.size(), missing)));
  for (const Reading& x : readings) {
    double& slot = r.rating[mi.at(x.modality)][ri.at(x.reader)][ci.at(x.kase)];
    if (!std::isnan(slot))
      throw Error(what + ", line " + std::to_string(x.line) + ": reader '" + x.reader +
                  "' rated case '" + x.kase + "' in modality '" + x.modality + "' twice");
    slot = x.rating;
  }
  for (size_t m = 0; m < r.modalities.size(); ++m)
    for (size_t j = 0; j < r.readers.size(); ++j)
      for (size_t k = 0; k < r.cases.size(); ++k)
        if (std::isnan(r.rating[m][j][k]))
          throw Error(what + ": reader '" + r.readers[j] + "' has no rating of case '" +
                      r.cases[k] + "' in modality '" + r.modalities[m] +
                      "' (every reader reads every case in every modality)");
  return r;
}

}  // namespace

Readings ParseReadings(const std::string& text, const std::string& what) {
  std::istringstream in(text);
  std::string line;
  std::vector<Reading> readings;
  std::map<std::string, int> truth;
  size_t n = 0;
  auto set_truth = [&](const std::string& kase, double t, size_t at) {
    if (t != 0 && t != 1)
      throw Error(what + ", line " + std::to_string(at) + ": truth " + std::to_string(t) +
                  " is not 0 (absent) or 1 (present)");
    const auto [it, added] = truth.emplace(kase, static_cast<int>(t));
    if (!added && it->second != static_cast<int>(t))
      throw Error(what + ", line " + std::to_string(at) + ": case '" + kase + "' has two truths");
  };
  std::getline(in, line);
  ++n;
  if (SplitCsv(line) == std::vector<std::string>{"reader", "modality", "case", "truth", "rating"}) {
    while (std::getline(in, line)) {
      ++n;
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      const std::vector<std::string> f = SplitCsv(line);
      const std::string where = what + ", line " + std::to_string(n);
      if (f.size() != 5) throw Error(where + ": not reader,modality,case,truth,rating");
      set_truth(f[2], Number(f[3], where), n);
      readings.push_back({f[0], f[1], f[2], Number(f[4], where), n});
    }
    return Assemble(readings, truth, what);
  }
  // iMRMC: a free header up to "BEGIN DATA:", then reader,case,modality,score.
  bool data = line.rfind("BEGIN DATA:", 0) == 0;
  while (std::getline(in, line)) {
    ++n;
    if (!data) {
      data = line.rfind("BEGIN DATA:", 0) == 0;
      continue;
    }
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::vector<std::string> f = SplitCsv(line);
    const std::string where = what + ", line " + std::to_string(n);
    if (f.size() != 4) throw Error(where + ": not reader,case,modality,score");
    if (f[0] == "-1")
      set_truth(f[1], Number(f[3], where), n);
    else
      readings.push_back({f[0], f[2], f[1], Number(f[3], where), n});
  }
  if (!data)
    throw Error(what +
                " is neither a CSV with the header reader,modality,case,truth,rating "
                "nor an iMRMC file (no 'BEGIN DATA:' line)");
  return Assemble(readings, truth, what);
}

Readings ReadReadings(const std::string& path) {
  return ParseReadings(ReadRegularFile(path, "readings file", kMaxTextFileBytes), "'" + path + "'");
}

namespace {

std::string Shortest(double v) {
  char b[32];
  const std::to_chars_result r = std::to_chars(b, b + sizeof b, v);
  return std::string(b, r.ptr);
}

}  // namespace

std::string ReadingsCsv(const Readings& r) {
  std::string out = "reader,modality,case,truth,rating\n";
  for (size_t j = 0; j < r.readers.size(); ++j)
    for (size_t m = 0; m < r.modalities.size(); ++m)
      for (size_t k = 0; k < r.cases.size(); ++k) {
        out += r.readers[j];
        out += ',';
        out += r.modalities[m];
        out += ',';
        out += r.cases[k];
        out += ',';
        out += std::to_string(r.truth[k]);
        out += ',';
        out += Shortest(r.rating[m][j][k]);
        out += '\n';
      }
  return out;
}

std::string ReadingsImrmc(const Readings& r, const std::string& description) {
  size_t present = 0;
  for (int t : r.truth) present += t == 1;
  std::string out = description + "\nN0=" + std::to_string(r.truth.size() - present) +
                    "\nN1=" + std::to_string(present) + "\nNR=" + std::to_string(r.readers.size()) +
                    "\nNM=" + std::to_string(r.modalities.size()) + "\n\nBEGIN DATA:\n";
  for (size_t k = 0; k < r.cases.size(); ++k) {
    out += "-1,";
    out += r.cases[k];
    out += ",truth,";
    out += std::to_string(r.truth[k]);
    out += '\n';
  }
  for (size_t j = 0; j < r.readers.size(); ++j)
    for (size_t m = 0; m < r.modalities.size(); ++m)
      for (size_t k = 0; k < r.cases.size(); ++k) {
        out += r.readers[j];
        out += ',';
        out += r.cases[k];
        out += ',';
        out += r.modalities[m];
        out += ',';
        out += Shortest(r.rating[m][j][k]);
        out += '\n';
      }
  return out;
}

double EmpiricalAuc(const std::vector<double>& present, const std::vector<double>& absent) {
  double s = 0;
  for (double x : present)
    for (double y : absent) s += x > y ? 1.0 : (x == y ? 0.5 : 0.0);
  return s / (static_cast<double>(present.size()) * static_cast<double>(absent.size()));
}

MrmcAnalysis AnalyzeMrmc(const Readings& readings, double confidence) {
  const size_t t = readings.modalities.size(), r = readings.readers.size(),
               n = readings.cases.size();
  if (r < 2) throw Error("MRMC analysis needs at least 2 readers, there are " + std::to_string(r));
  std::vector<size_t> present, absent;
  for (size_t k = 0; k < n; ++k) (readings.truth[k] ? present : absent).push_back(k);
  if (present.size() < 2 || absent.size() < 2)
    throw Error("MRMC analysis needs at least 2 cases of each truth");
  MrmcAnalysis a;
  a.confidence = confidence;
  a.absent = static_cast<int64_t>(absent.size());
  a.present = static_cast<int64_t>(present.size());
  const auto n0 = static_cast<double>(absent.size()), n1 = static_cast<double>(present.size());
  // Each (modality, reader)'s AUC with each case left out, from the kernel's sums: removing a
  // present case takes its row, an absent case its column.
  const size_t p = t * r;
  std::vector<std::vector<double>> left_out(p, std::vector<double>(n));
  a.auc.assign(t, std::vector<double>(r));
  for (size_t m = 0; m < t; ++m)
    for (size_t j = 0; j < r; ++j) {
      const std::vector<double>& x = readings.rating[m][j];
      std::vector<double> row(n, 0.0);  // each case's kernel sum against the other truth
      double total = 0;
      for (size_t i : present)
        for (size_t k : absent) {
          const double psi = x[i] > x[k] ? 1.0 : (x[i] == x[k] ? 0.5 : 0.0);
          row[i] += psi;
          row[k] += psi;
          total += psi;
        }
      a.auc[m][j] = total / (n0 * n1);
      for (size_t i : present) left_out[m * r + j][i] = (total - row[i]) / (n0 * (n1 - 1));
      for (size_t k : absent) left_out[m * r + j][k] = (total - row[k]) / ((n0 - 1) * n1);
    }
  // The jackknife covariances: (n - 1) / n sum_k (A(k) - mean A(.)) (B(k) - mean B(.)).
  std::vector<double> mean(p, 0.0);
  for (size_t q = 0; q < p; ++q) {
    for (double v : left_out[q]) mean[q] += v;
    mean[q] /= static_cast<double>(n);
  }
  auto covariance = [&](size_t u, size_t v) {
    double s = 0;
    for (size_t k = 0; k < n; ++k) s += (left_out[u][k] - mean[u]) * (left_out[v][k] - mean[v]);
    return s * static_cast<double>(n - 1) / static_cast<double>(n);
  };
  double sums[4] = {0, 0, 0, 0}, counts[4] = {0, 0, 0, 0};
  std::vector<double> cov2_of(t, 0.0);
  for (size_t m = 0; m < t; ++m)
    for (size_t j = 0; j < r; ++j)
      for (size_t m2 = 0; m2 < t; ++m2)
        for (size_t j2 = 0; j2 < r; ++j2) {
          const int kind = (m != m2 ? 1 : 0) + (j != j2 ? 2 : 0);  // 0 Var, 1 Cov1, 2 Cov2, 3 Cov3
          const double c = covariance(m * r + j, m2 * r + j2);
          sums[kind] += c;
          counts[kind] += 1;
          if (kind == 2) cov2_of[m] += c / static_cast<double>(r * (r - 1));
        }
  a.var = sums[0] / counts[0];
  a.cov2 = sums[2] / counts[2];
  if (t > 1) {
    a.cov1 = sums[1] / counts[1];
    a.cov3 = sums[3] / counts[3];
  }
  // The mean squares of the AUCs' two-way layout.
  const auto R = static_cast<double>(r), T = static_cast<double>(t);
  std::vector<double> by_modality(t, 0.0), by_reader(r, 0.0);
  double grand = 0;
  for (size_t m = 0; m < t; ++m)
    for (size_t j = 0; j < r; ++j) {
      by_modality[m] += a.auc[m][j] / R;
      by_reader[j] += a.auc[m][j] / T;
      grand += a.auc[m][j] / (R * T);
    }
  for (size_t m = 0; m < t; ++m) a.ms_t += R * std::pow(by_modality[m] - grand, 2);
  for (size_t j = 0; j < r; ++j) a.ms_r += T * std::pow(by_reader[j] - grand, 2);
  a.ms_r /= R - 1;
  if (t > 1) {
    a.ms_t /= T - 1;
    for (size_t m = 0; m < t; ++m)
      for (size_t j = 0; j < r; ++j)
        a.ms_tr += std::pow(a.auc[m][j] - by_modality[m] - by_reader[j] + grand, 2);
    a.ms_tr /= (T - 1) * (R - 1);
  }
  // E[MS(T x R)] = s2_TR + Var - Cov1 - Cov2 + Cov3;
  // E[MS(R)] = T s2_R + s2_TR + Var + (T - 1) Cov1 - Cov2 - (T - 1) Cov3.
  a.var_treatment_reader = t > 1 ? a.ms_tr - a.var + a.cov1 + a.cov2 - a.cov3 : 0;
  a.var_reader =
      (a.ms_r - a.var_treatment_reader - a.var - (T - 1) * a.cov1 + a.cov2 + (T - 1) * a.cov3) / T;
  const double alpha = 1 - confidence;
  // One modality, readers random: Hillis's single-modality df.
  for (size_t m = 0; m < t; ++m) {
    double ms = 0;
    for (size_t j = 0; j < r; ++j) ms += std::pow(a.auc[m][j] - by_modality[m], 2);
    ms /= R - 1;
    const double denominator = ms + R * std::max(cov2_of[m], 0.0);
    ModalityAuc s;
    s.auc = by_modality[m];
    s.standard_error = std::sqrt(denominator / R);
    s.df = ms > 0 ? denominator * denominator / (ms * ms / (R - 1))
                  : std::numeric_limits<double>::infinity();
    const double q = std::isfinite(s.df)
                         ? boost::math::quantile(boost::math::students_t(s.df), 1 - alpha / 2)
                         : boost::math::quantile(boost::math::normal(), 1 - alpha / 2);
    s.ci_low = s.auc - q * s.standard_error;
    s.ci_high = s.auc + q * s.standard_error;
    a.modality.push_back(s);
  }
  if (t < 2) return a;
  // Readers random: F = MS(T) / (MS(T x R) + R max(Cov2 - Cov3, 0)) on (T - 1, ddf_H).
  const double between = std::max(a.cov2 - a.cov3, 0.0);
  const double denominator = a.ms_tr + R * between;
  a.random.df1 = T - 1;
  a.random.df2 = a.ms_tr > 0 ? denominator * denominator / (a.ms_tr * a.ms_tr / ((T - 1) * (R - 1)))
                             : std::numeric_limits<double>::infinity();
  a.random.statistic = a.ms_t / denominator;
  if (std::isfinite(a.random.df2))
    a.random.p_value = boost::math::cdf(boost::math::complement(
        boost::math::fisher_f(a.random.df1, a.random.df2), a.random.statistic));
  else
    a.random.p_value = boost::math::cdf(boost::math::complement(
        boost::math::chi_squared(a.random.df1), a.random.statistic * a.random.df1));
  // Readers fixed: chi-square = (T - 1) MS(T) / (Var - Cov1 + (R - 1) max(Cov2 - Cov3, 0)).
  const double fixed_denominator = a.var - a.cov1 + (R - 1) * between;
  a.fixed.df1 = T - 1;
  a.fixed.df2 = std::numeric_limits<double>::infinity();
  a.fixed.statistic = (T - 1) * a.ms_t / fixed_denominator;
  a.fixed.p_value = boost::math::cdf(
      boost::math::complement(boost::math::chi_squared(a.fixed.df1), a.fixed.statistic));
  for (size_t m = 0; m < t; ++m)
    for (size_t m2 = m + 1; m2 < t; ++m2)
      for (MrmcTest* test : {&a.random, &a.fixed}) {
        MrmcDifference d;
        d.a = m;
        d.b = m2;
        d.estimate = by_modality[m] - by_modality[m2];
        const bool random = test == &a.random;
        d.df = random ? a.random.df2 : std::numeric_limits<double>::infinity();
        d.standard_error = std::sqrt(2 / R * (random ? denominator : fixed_denominator));
        const bool t_dist = std::isfinite(d.df);
        const double q = t_dist
                             ? boost::math::quantile(boost::math::students_t(d.df), 1 - alpha / 2)
                             : boost::math::quantile(boost::math::normal(), 1 - alpha / 2);
        d.ci_low = d.estimate - q * d.standard_error;
        d.ci_high = d.estimate + q * d.standard_error;
        const double z = std::fabs(d.estimate) / d.standard_error;
        d.p_value =
            2 * (t_dist
                     ? boost::math::cdf(boost::math::complement(boost::math::students_t(d.df), z))
                     : boost::math::cdf(boost::math::complement(boost::math::normal(), z)));
        test->differences.push_back(d);
      }
  return a;
}

}  // namespace stereobs::stats
