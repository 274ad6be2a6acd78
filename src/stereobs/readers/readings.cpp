#include "stereobs/readers/readings.h"

#include <algorithm>
#include <cmath>
#include <set>

#include <nlohmann/json.hpp>

#include "stereobs/core/error.h"
#include "stereobs/core/files.h"
#include "stereobs/readers/session.h"

namespace stereobs::readers {
namespace {

using nlohmann::json;

// models.csv: reader,modality,case,truth,rating -> [reader][modality][case] = rating.
std::map<std::string, std::map<std::string, std::map<std::string, double>>> ReadModels(
    const std::filesystem::path& path) {
  std::map<std::string, std::map<std::string, std::map<std::string, double>>> out;
  const std::string text = ReadRegularFile(path.string(), "models' ratings", kMaxTextFileBytes);
  size_t start = text.find('\n');
  if (text.rfind("reader,modality,case,truth,rating", 0) != 0 || start == std::string::npos)
    throw Error("models' ratings '" + path.string() + "': not reader,modality,case,truth,rating");
  int64_t line = 1;
  for (++start; start < text.size();) {
    const size_t end = std::min(text.find('\n', start), text.size());
    ++line;
    const std::string row = text.substr(start, end - start);
    start = end + 1;
    if (row.empty()) continue;
    std::vector<std::string> f;
    size_t a = 0;
    while (true) {
      const size_t c = row.find(',', a);
      f.push_back(row.substr(a, c == std::string::npos ? std::string::npos : c - a));
      if (c == std::string::npos) break;
      a = c + 1;
    }
    char* tail = nullptr;
    const double v = f.size() == 5 ? std::strtod(f[4].c_str(), &tail) : 0;
    if (f.size() != 5 || tail == f[4].c_str() || *tail != '\0' || !std::isfinite(v))
      throw Error("models' ratings '" + path.string() + "' line " + std::to_string(line) +
                  ": not reader,modality,case,truth,rating with a finite rating");
    out[f[0]][f[1]][f[2]] = v;
  }
  return out;
}

std::vector<CalibrationModel> ReadCalibration(const std::filesystem::path& path) {
  std::vector<CalibrationModel> out;
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return out;
  try {
    const json doc = json::parse(ReadRegularFile(path.string(), "calibration", kMaxTextFileBytes));
    for (const json& e : doc) {
      CalibrationModel m;
      m.observer = e.at("observer").get<std::string>();
      m.reader = e.at("reader").get<std::string>();
      m.modality = e.at("modality").get<std::string>();
      m.internal_noise = e.at("internal_noise").get<double>();
      const auto ds = e.at("mean_difference").get<std::vector<double>>();
      const auto k = e.at("covariance").get<std::vector<std::vector<double>>>();
      const Eigen::Index n = static_cast<Eigen::Index>(ds.size());
      if (n == 0 || static_cast<Eigen::Index>(k.size()) != n)
        throw Error("observer " + m.observer + ": covariance and mean difference differ in size");
      m.mean_difference = Eigen::Map<const Eigen::VectorXd>(ds.data(), n);
      m.covariance.resize(n, n);
      for (Eigen::Index a = 0; a < n; ++a) {
        if (static_cast<Eigen::Index>(k[a].size()) != n)
          throw Error("observer " + m.observer + ": the covariance is not square");
        for (Eigen::Index b = 0; b < n; ++b) m.covariance(a, b) = k[a][b];
      }
      out.push_back(std::move(m));
    }
  } catch (const json::exception& e) {
    throw Error("calibration '" + path.string() + "': malformed: " + e.what());
  } catch (const Error& e) {
    throw Error("calibration '" + path.string() + "': " + e.what());
  }
  return out;
}

}  // namespace

bool IsReaderStudy(const std::filesystem::path& path) {
  std::error_code ec;
  return std::filesystem::is_directory(path, ec) &&
         std::filesystem::exists(path / "study.json", ec);
}

StudyReadings ReadStudyReadings(const std::filesystem::path& dir) {
  const ReaderStudy study = ReaderStudy::Load(dir);
  const ReaderRegistry registry = ReaderRegistry::Load(study);
  StudyReadings out;
  out.task = study.task();
  const bool two_afc = study.task() == ReaderTask::kTwoAfc;

  // The "cases" of the analysis: the test cases, or the trials.
  std::vector<std::string> items;
  std::vector<int> truth;
  if (two_afc) {
    for (const Trial& t : study.trials()) items.push_back(t.id), truth.push_back(1);
  } else {
    for (const StudyCase& c : study.cases())
      items.push_back(c.id), truth.push_back(study.truth().cases.at(c.id));
  }
  std::map<std::string, size_t> index;
  for (size_t i = 0; i < items.size(); ++i) index[items[i]] = i;
  const std::vector<std::string>& modalities = study.modalities();
  auto fill = [&](stats::Readings& r) {
    r.modalities = modalities;
    r.cases = items;
    r.truth = truth;
    r.rating.assign(modalities.size(), {});
  };
  fill(out.readers);
  fill(out.models);

  for (const Reader& reader : registry.readers()) {
    const std::vector<Answer> answers =
        Journal::Read(study.dir() / "journals" / (reader.name + ".jsonl"), reader.name);
    std::vector<std::vector<double>> ratings(modalities.size(),
                                             std::vector<double>(items.size(), NAN));
    size_t count = 0;
    for (const Answer& a : answers) {
      if (a.item.phase != "test") continue;
      const auto m = std::find(modalities.begin(), modalities.end(), a.item.modality);
      const auto c = index.find(a.item.id);
      if (m == modalities.end() || c == index.end()) continue;
      double value = a.rating;
      if (two_afc) value = study.truth().trials.at(a.item.id) == a.rating ? 1 : 0;
      ratings[m - modalities.begin()][c->second] = value;
      ++count;
    }
    if (count < modalities.size() * items.size()) {
      out.incomplete.push_back(reader.name + ": " + std::to_string(count) + " of " +
                               std::to_string(modalities.size() * items.size()) + " test answers");
      continue;
    }
    out.readers.readers.push_back(reader.name);
    for (size_t m = 0; m < modalities.size(); ++m) out.readers.rating[m].push_back(ratings[m]);
  }

  // The models, by kind: a statistic per case; 2AFC: whether the signal's case scored higher.
  for (const auto& [name, by_modality] : ReadModels(dir / "models.csv")) {
    for (const auto& [modality, by_case] : by_modality) {
      std::vector<double> v;
      for (size_t i = 0; i < items.size(); ++i) {
        if (!two_afc) {
          const auto it = by_case.find(items[i]);
          if (it == by_case.end())
            throw Error("models' ratings: " + name + " has no rating of case " + items[i]);
          v.push_back(it->second);
          continue;
        }
        const Trial& t = study.trials()[i];
        const int s = study.truth().trials.at(t.id);
        const auto signal = by_case.find(t.interval[s - 1]),
                   other = by_case.find(t.interval[2 - s]);
        if (signal == by_case.end() || other == by_case.end())
          throw Error("models' ratings: " + name + " misses a case of trial " + t.id);
        v.push_back(signal->second > other->second    ? 1.0
                    : signal->second == other->second ? 0.5
                                                      : 0.0);
      }
      out.model_ratings[name][modality] = v;
    }
    bool complete = true;
    for (const std::string& m : modalities) complete = complete && by_modality.count(m);
    if (!complete) continue;
    out.models.readers.push_back(name);
    for (size_t m = 0; m < modalities.size(); ++m)
      out.models.rating[m].push_back(out.model_ratings[name][modalities[m]]);
  }
  out.calibration = ReadCalibration(dir / "calibration.json");
  return out;
}

}  // namespace stereobs::readers
