#include "stereobs/readers/reader_study.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <numeric>
#include <set>

#include <nlohmann/json.hpp>

#include "stereobs/core/bytes.h"
#include "stereobs/core/error.h"
#include "stereobs/core/files.h"
#include "stereobs/core/parallel.h"
#include "stereobs/display/display_model.h"
#include "stereobs/io/atomic_file.h"
#include "stereobs/io/output_directory.h"
#include "stereobs/io/png.h"
#include "stereobs/observer/observer_set.h"
#include "stereobs/readers/ids.h"
#include "stereobs/readers/session.h"
#include "stereobs/study/pipeline.h"
#include "stereobs/study/study_config.h"

namespace stereobs::readers {

std::string ChecksumHex(std::string_view bytes) {
  char s[17];
  std::snprintf(s, sizeof s, "%016llx", static_cast<unsigned long long>(Checksum64(bytes)));
  return s;
}

const char* TaskName(ReaderTask task) { return task == ReaderTask::kRating ? "rating" : "2afc"; }
const char* ScaleName(RatingScale scale) { return scale == RatingScale::kFive ? "1-5" : "0-100"; }

const std::vector<std::string>& PresentationModes() {
  static const std::vector<std::string> modes = {"sbs",  "sbs-crossed", "sbs-half", "tb", "tb-half",
                                                 "rows", "columns",     "anaglyph", "2d"};
  return modes;
}

bool IsStereoMode(const std::string& mode) {
  return mode != "2d" && std::find(PresentationModes().begin(), PresentationModes().end(), mode) !=
                             PresentationModes().end();
}

namespace {

using nlohmann::json;

const std::vector<std::string> kModalities = {"stereo", "left", "right"};

// One eye's displayed image as the screen receives it: gray levels G / (2^png_bits - 1).
Image<uint16_t> ScreenLevels(const Image<float>& shown, int png_bits) {
  const double top = png_bits == 16 ? 65535.0 : 255.0;
  Image<uint16_t> out(shown.width(), shown.height());
  for (int64_t i = 0; i < shown.size(); ++i) {
    const double c = std::clamp(static_cast<double>(shown.data()[i]), 0.0, 1.0);
    out.data()[i] = static_cast<uint16_t>(std::lround(c * top));
  }
  return out;
}

void WriteLevels(const std::string& path, const Image<uint16_t>& levels, int png_bits) {
  if (png_bits == 16) return io::WritePngGray16(path, levels);
  Image<uint8_t> gray(levels.width(), levels.height());
  for (int64_t i = 0; i < levels.size(); ++i)
    gray.data()[i] = static_cast<uint8_t>(levels.data()[i]);
  io::WritePngGray(path, gray);
}

void CheckOptions(const ReaderStudyOptions& o, const study::StudyPipeline& pipeline) {
  if (!o.crosstalk)
    throw Error(
        "reader-study make: choose --crosstalk simulated (the images carry the display model's "
        "crosstalk, for a viewer with none of its own: a mirror stereoscope, a headset) or "
        "--crosstalk none (the physical display adds its own); docs/readers.md");
  if (o.bits != 8 && o.bits != 16)
    throw Error("reader-study make: --bits must be 8 or 16, not " + std::to_string(o.bits));
  if (o.cases < 2) throw Error("reader-study make: --cases must be at least 2 per class");
  if (o.training_cases < 0) throw Error("reader-study make: --training-cases must be >= 0");
  if (o.time_limit && !(*o.time_limit > 0 && *o.time_limit <= 3600))
    throw Error("reader-study make: --time-limit must be in (0, 3600] seconds");
  if (o.modalities.empty()) throw Error("reader-study make: --modalities names none");
  std::set<std::string> seen;
  for (const std::string& m : o.modalities) {
    if (std::find(kModalities.begin(), kModalities.end(), m) == kModalities.end())
      throw Error("reader-study make: unknown modality '" + m + "' (valid: stereo, left, right)");
    if (!seen.insert(m).second)
      throw Error("reader-study make: modality '" + m + "' is named twice");
  }
  for (const std::string& r : o.readers) CheckReaderName(r);
  const observer::ImageSplit& split = pipeline.split();
  if (o.cases > split.test)
    throw Error("reader-study make: --cases " + std::to_string(o.cases) +
                " per class, but the study has " + std::to_string(split.test) +
                " test images per class; lower --cases or raise study.images_per_class");
  if (o.training_cases > split.train)
    throw Error("reader-study make: --training-cases " + std::to_string(o.training_cases) +
                " exceeds the study's " + std::to_string(split.train) + " training images");
  const display::DisplayParams& d = pipeline.display().params();
  if (*o.crosstalk == CrosstalkInImages::kSimulated && (d.luminance || d.profile) &&
      (d.crosstalk_left != 0 || d.crosstalk_right != 0 || d.profile))
    throw Error(
        "reader-study make: --crosstalk simulated needs the display model's crosstalk in gray "
        "levels; with display.luminance or display.profile it acts in luminance, which the "
        "screen's gray levels cannot carry without the physical display's own response. Use "
        "--crosstalk none, or a configuration without a luminance model");
  if (d.bits > 8 && o.bits == 8)
    throw Error("reader-study make: display.bits = " + std::to_string(d.bits) +
                " gray levels do not fit 8-bit PNGs; use --bits 16");
}

// What the screen receives for one image: the rendered frame, the simulated crosstalk when
// asked, the display's gray-level range.
render::StereoPair ScreenPair(const study::StudyPipeline& p, const object::ImageKey& key,
                              bool crosstalk) {
  render::StereoPair pair = p.render().caster.RenderStereo(p.model().Generate(key), p.render().rig);
  const display::DisplayParams& d = p.display().params();
  if (crosstalk) display::ApplyCrosstalk(pair, d.crosstalk_left, d.crosstalk_right);
  if (d.bits > 0) {
    display::QuantizeToBits(pair.left, d.bits);
    display::QuantizeToBits(pair.right, d.bits);
  }
  return pair;
}

// The finished study's points/NNN/test_statistics.csv, for the cases: each observer's statistic
// must be this run's, bit for bit (the same images, the same templates).
void CheckAgainstFinished(const std::string& dir, int64_t point, const study::StudyResult& result,
                          int64_t cases) {
  char name[32];
  std::snprintf(name, sizeof name, "points/%03lld/test_statistics.csv",
                static_cast<long long>(point));
  const std::filesystem::path path = std::filesystem::path(dir) / name;
  const std::string text =
      ReadRegularFile(path.string(), "finished study's test statistics", kMaxTextFileBytes);
  std::vector<std::vector<std::string>> rows;
  size_t start = 0;
  while (start < text.size()) {
    const size_t end = std::min(text.find('\n', start), text.size());
    std::vector<std::string> f;
    size_t a = start;
    while (a <= end) {
      const size_t c = std::min(text.find(',', a), end);
      f.push_back(text.substr(a, c - a));
      a = c + 1;
    }
    rows.push_back(std::move(f));
    start = end + 1;
  }
  if (rows.empty()) throw Error("'" + path.string() + "' is empty");
  const std::vector<std::string>& header = rows[0];
  std::map<std::string, const std::vector<std::string>*> by_case;
  for (size_t i = 1; i < rows.size(); ++i)
    if (!rows[i].empty()) by_case[rows[i][0]] = &rows[i];
  for (const observer::ObserverResult& r : result.observers) {
    const auto col = std::find(header.begin(), header.end(), r.spec.name);
    if (col == header.end())
      throw Error("'" + path.string() + "' has no column for observer " + r.spec.name +
                  ": the finished study is not of this configuration");
    const size_t c = static_cast<size_t>(col - header.begin());
    for (int h = 0; h < 2; ++h)
      for (int64_t t = 0; t < cases; ++t) {
        const std::string key =
            std::string(h ? "present_" : "absent_") + std::to_string(result.first_test + t);
        const auto row = by_case.find(key);
        char mine[40];
        std::snprintf(mine, sizeof mine, "%.17g", r.statistics[h][t]);
        if (row == by_case.end() || row->second->size() <= c ||
            std::strtod((*row->second)[c].c_str(), nullptr) != r.statistics[h][t])
          throw Error("the finished study '" + dir + "' scored image " + key + " by " +
                      r.spec.name + " as " +
                      (row == by_case.end() || row->second->size() <= c ? std::string("nothing")
                                                                        : (*row->second)[c]) +
                      ", this run as " + mine +
                      ": it was made by another build or configuration; nothing was written");
      }
  }
}

struct PlannedCase {
  std::string id;
  object::ImageKey key;
  int64_t test = -1;  // test image t, or -1 for a training case
};

json CueJson(const observer::Roi& roi) {
  return {{"x0", roi.x0}, {"y0", roi.y0}, {"size", roi.size}};
}

}  // namespace

void MakeReaderStudy(const Config& base, const ReaderStudyOptions& o, const std::string& dir,
                     bool force) {
  const std::vector<SweepPoint> points = base.SweepPoints();
  if (points.size() > 1 && (o.point < 0 || o.point >= static_cast<int64_t>(points.size())))
    throw Error("reader-study make: the configuration sweeps " + std::to_string(points.size()) +
                " points; choose one with --point 0.." + std::to_string(points.size() - 1));
  if (points.size() == 1 && o.point > 0)
    throw Error("reader-study make: --point " + std::to_string(o.point) +
                ", but the configuration has one point (--point 0)");
  const Config config = base.AtPoint(points[points.size() > 1 ? o.point : 0]);
  if (config.GetString("study.task") != "detection")
    throw Error(
        "reader-study make: study.task must be \"detection\" (readers rate whether the "
        "signal is there), not \"" +
        config.GetString("study.task") + "\"");
  study::CheckConfig(config);
  const study::StudyPipeline pipeline(config);
  CheckOptions(o, pipeline);
  const ThreadLimit threads(o.threads);
  pipeline.CheckMemory(threads.threads());
  const uint64_t seed = o.seed ? *o.seed : static_cast<uint64_t>(config.GetInt("study.seed"));

  io::OutputDirectory out = io::OutputDirectory::Open(dir, force);
  const std::filesystem::path root = out.path();
  std::filesystem::create_directories(root / "cases");
  std::filesystem::create_directories(root / "journals");

  // The models' ratings: the point's own test statistics.
  ProgressReporter study_progress(pipeline.ImagesPerRun(), "study");
  const study::StudyResult result = pipeline.Run(&study_progress);
  study_progress.Done();
  if (!o.from_study.empty())
    CheckAgainstFinished(o.from_study, points.size() > 1 ? o.point : 0, result, o.cases);

  // Case ids in an order drawn from the seed, so that no id says its truth.
  const bool two_afc = o.task == ReaderTask::kTwoAfc;
  std::vector<PlannedCase> tests, training;
  for (int64_t t = 0; t < o.cases; ++t)
    for (object::Hypothesis h : {object::Hypothesis::kAbsent, object::Hypothesis::kPresent})
      tests.push_back({"", {h, static_cast<uint32_t>(result.first_test + t)}, t});
  for (int64_t i = 0; i < o.training_cases; ++i)
    for (object::Hypothesis h : {object::Hypothesis::kAbsent, object::Hypothesis::kPresent})
      training.push_back({"", {h, static_cast<uint32_t>(i)}, -1});
  const std::vector<size_t> test_order = Permutation(tests.size(), seed, kStreamCaseIds);
  const std::vector<size_t> training_order = Permutation(training.size(), seed, kStreamTrainingIds);
  std::vector<PlannedCase> cases(tests.size()), training_cases(training.size());
  for (size_t i = 0; i < tests.size(); ++i) {
    cases[i] = tests[test_order[i]];
    cases[i].id = NumberedId("c", i + 1, tests.size());
  }
  for (size_t i = 0; i < training.size(); ++i) {
    training_cases[i] = training[training_order[i]];
    training_cases[i].id = NumberedId("t", i + 1, training.size());
  }

  // The images, in parallel: each case writes its own two files.
  std::vector<PlannedCase> all = cases;
  all.insert(all.end(), training_cases.begin(), training_cases.end());
  const bool simulated = *o.crosstalk == CrosstalkInImages::kSimulated;
  std::vector<std::array<std::string, 2>> checksums(all.size());
  std::vector<std::array<uint64_t, 2>> sizes(all.size());
  int64_t width = 0, height = 0;
  ProgressReporter image_progress(static_cast<int64_t>(all.size()), "reader images");
  ParallelFor(0, static_cast<int64_t>(all.size()), [&](int64_t i) {
    const render::StereoPair pair = ScreenPair(pipeline, all[i].key, simulated);
    for (int eye = 0; eye < 2; ++eye) {
      const std::string name = "cases/" + all[i].id + (eye == 0 ? "-left.png" : "-right.png");
      WriteLevels((root / name).string(), ScreenLevels(eye == 0 ? pair.left : pair.right, o.bits),
                  o.bits);
      const std::string bytes =
          ReadRegularFile((root / name).string(), "reader image", kMaxTextFileBytes);
      checksums[i][eye] = ChecksumHex(bytes);
      sizes[i][eye] = bytes.size();
    }
    if (i == 0) width = pair.left.width(), height = pair.left.height();
    image_progress.Add(1);
  });
  image_progress.Done();

  json files = json::object();
  auto case_json = [&](size_t i) {
    json images = json::array();
    for (int eye = 0; eye < 2; ++eye) {
      const std::string name = "cases/" + all[i].id + (eye == 0 ? "-left.png" : "-right.png");
      images.push_back(name);
      files[name] = {{"bytes", sizes[i][eye]}, {"checksum64", checksums[i][eye]}};
    }
    return json{{"id", all[i].id}, {"images", images}};
  };
  json case_list = json::array(), training_list = json::array();
  for (size_t i = 0; i < cases.size(); ++i) case_list.push_back(case_json(i));
  for (size_t i = 0; i < training_cases.size(); ++i)
    training_list.push_back(case_json(cases.size() + i));

  // Truth, never served.
  json truth_cases = json::object(), trials_truth = json::object();
  for (const PlannedCase& c : all)
    truth_cases[c.id] = {{"truth", c.key.hypothesis == object::Hypothesis::kPresent ? 1 : 0},
                         {"image", std::string(object::HypothesisName(c.key.hypothesis)) + " " +
                                       std::to_string(c.key.index)},
                         {"phase", c.test >= 0 ? "test" : "training"}};

  // 2AFC: each present case beside an absent one (the pairing and the signal's interval drawn
  // from the seed).
  json trial_list = json::array(), training_trial_list = json::array();
  if (two_afc) {
    auto make_trials = [&](const std::vector<PlannedCase>& group, const char* prefix,
                           uint64_t stream, json& list) {
      std::vector<std::string> present, absent;
      for (const PlannedCase& c : group)
        (c.key.hypothesis == object::Hypothesis::kPresent ? present : absent).push_back(c.id);
      std::sort(present.begin(), present.end());
      std::sort(absent.begin(), absent.end());
      const std::vector<size_t> pairing = Permutation(absent.size(), seed, stream);
      for (size_t i = 0; i < present.size(); ++i) {
        const std::string id = NumberedId(prefix, i + 1, present.size());
        const int signal = 1 + static_cast<int>(UniformBits(seed, stream + 1, i) & 1);
        std::array<std::string, 2> intervals = {present[i], absent[pairing[i]]};
        if (signal == 2) std::swap(intervals[0], intervals[1]);
        list.push_back({{"id", id}, {"intervals", intervals}});
        trials_truth[id] = {{"signal_interval", signal}};
      }
    };
    make_trials(cases, "p", kStreamTrials, trial_list);
    make_trials(training_cases, "q", kStreamTrainingTrials, training_trial_list);
  }

  json cues = {{"left", CueJson(result.roi[0])}, {"right", CueJson(result.roi[1])}};
  json manifest = {
      {"format", kReaderStudyFormat},
      {"software", {{"name", "stereobs"}, {"version", STEREOBS_VERSION}}},
      {"task", TaskName(o.task)},
      {"scale", ScaleName(o.scale)},
      {"modalities", o.modalities},
      {"cue", o.cue},
      {"cue_boxes", cues},
      {"time_limit_s", o.time_limit ? json(*o.time_limit) : json(nullptr)},
      {"width", width},
      {"height", height},
      {"bits", o.bits},
      {"display_bits", pipeline.display().params().bits},
      {"crosstalk", simulated ? "simulated" : "none"},
      {"simulated_crosstalk", simulated ? json{pipeline.display().params().crosstalk_left,
                                               pipeline.display().params().crosstalk_right}
                                        : json(nullptr)},
      {"display", pipeline.display().Describe()},
      {"seed", seed},
      {"cases", case_list},
      {"training", training_list},
      {"files", files}};
  if (points.size() > 1) manifest["point"] = o.point;
  if (!o.from_study.empty()) manifest["from_study"] = o.from_study;
  if (two_afc) {
    manifest["trials"] = trial_list;
    manifest["training_trials"] = training_trial_list;
  }
  io::WriteTextFile((root / "truth.json").string(),
                    json{{"cases", truth_cases}, {"trials", trials_truth}}.dump(1) + "\n");
  io::WriteTextFile((root / "config.toml").string(), config.ToToml());

  // The model observers as readers: each observer of a view the readers read, named by its
  // kind; each case's statistic from the study's test statistics.
  std::string models = "reader,modality,case,truth,rating\n";
  json calibration = json::array();
  for (const observer::ObserverResult& r : result.observers) {
    const std::string view = observer::ViewName(r.spec.view);
    if (std::find(o.modalities.begin(), o.modalities.end(), view) == o.modalities.end()) continue;
    const std::string reader = r.spec.kind->name();
    for (const PlannedCase& c : cases) {
      const int truth = c.key.hypothesis == object::Hypothesis::kPresent ? 1 : 0;
      char line[160];
      std::snprintf(line, sizeof line, "%s,%s,%s,%d,%.17g\n", reader.c_str(), view.c_str(),
                    c.id.c_str(), truth, r.statistics[truth][c.test]);
      models += line;
    }
    // The CHO's internal noise, calibrated against readers (stats/human_model.h), needs the
    // covariance and mean difference of its features: ds = (K + eps diag K) w.
    if (r.spec.kind->internal_noise() && r.spec.kind->rule() == observer::Rule::kHotelling &&
        r.covariance.rows() == r.template_w.size() && r.covariance.rows() > 0) {
      const double eps = config.GetFloat("observer.internal_noise");
      Eigen::MatrixXd k = r.covariance;
      k.diagonal() *= 1 + eps;
      const Eigen::VectorXd ds = k * r.template_w;
      json cov = json::array();
      for (Eigen::Index a = 0; a < r.covariance.rows(); ++a) {
        json row = json::array();
        for (Eigen::Index b = 0; b < r.covariance.cols(); ++b) row.push_back(r.covariance(a, b));
        cov.push_back(row);
      }
      calibration.push_back(
          {{"observer", r.spec.name},
           {"reader", reader},
           {"modality", view},
           {"internal_noise", eps},
           {"covariance", cov},
           {"mean_difference", std::vector<double>(ds.data(), ds.data() + ds.size())}});
    }
  }
  io::WriteTextFile((root / "models.csv").string(), models);
  io::WriteTextFile((root / "calibration.json").string(), calibration.dump(1) + "\n");
  // The manifest last: a directory without it is no reader study.
  io::WriteTextFile((root / "study.json").string(), manifest.dump(1) + "\n");
  out.Commit();

  if (!o.readers.empty()) {
    const ReaderStudy made = ReaderStudy::Load(dir);
    ReaderRegistry registry = ReaderRegistry::Load(made);
    registry.Add(made, o.readers);
  }
}

// ---------------------------------------------------------------------------------------------

namespace {

[[noreturn]] void Bad(const std::filesystem::path& file, const std::string& why) {
  throw Error("reader study '" + file.string() + "': " + why);
}

json ReadJsonFile(const std::filesystem::path& path, const char* what) {
  const std::string text = ReadRegularFile(path.string(), what, kMaxTextFileBytes);
  try {
    return json::parse(text);
  } catch (const json::exception& e) {
    Bad(path, std::string("not valid JSON: ") + e.what());
  }
}

// A path the manifest names: relative, under cases/, no "..", a regular file (not a link).
std::filesystem::path ImagePath(const std::filesystem::path& dir, const std::string& name,
                                const std::filesystem::path& manifest) {
  const std::filesystem::path p(name);
  bool ok = !name.empty() && p.is_relative() && name.rfind("cases/", 0) == 0 &&
            name.find('\\') == std::string::npos;
  for (const auto& part : p)
    if (part == ".." || part == ".") ok = false;
  if (!ok) Bad(manifest, "image path '" + name + "' is not a file under cases/");
  const std::filesystem::path full = dir / p;
  std::error_code ec;
  const auto status = std::filesystem::symlink_status(full, ec);
  if (ec || !std::filesystem::is_regular_file(status))
    Bad(manifest, "image '" + name + "' is missing or not a regular file");
  return full;
}

bool ValidId(const std::string& id) {
  if (id.empty() || id.size() > 40) return false;
  return std::all_of(id.begin(), id.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_';
  });
}

}  // namespace

ReaderStudy ReaderStudy::Load(const std::filesystem::path& dir) {
  ReaderStudy s;
  s.dir_ = dir;
  const std::filesystem::path manifest_path = dir / "study.json";
  const json m = ReadJsonFile(manifest_path, "reader study manifest");
  try {
    if (!m.is_object() || m.value("format", "") != kReaderStudyFormat)
      Bad(manifest_path, std::string("not a reader study (format \"") + kReaderStudyFormat +
                             "\" expected); make one with stereobs reader-study make");
    const std::string task = m.at("task").get<std::string>();
    if (task != "rating" && task != "2afc") Bad(manifest_path, "unknown task '" + task + "'");
    s.task_ = task == "rating" ? ReaderTask::kRating : ReaderTask::kTwoAfc;
    const std::string scale = m.at("scale").get<std::string>();
    if (scale != "1-5" && scale != "0-100") Bad(manifest_path, "unknown scale '" + scale + "'");
    s.scale_ = scale == "1-5" ? RatingScale::kFive : RatingScale::kHundred;
    s.modalities_ = m.at("modalities").get<std::vector<std::string>>();
    if (s.modalities_.empty()) Bad(manifest_path, "no modality");
    for (const std::string& mod : s.modalities_)
      if (std::find(kModalities.begin(), kModalities.end(), mod) == kModalities.end())
        Bad(manifest_path, "unknown modality '" + mod + "'");
    s.seed_ = m.at("seed").get<uint64_t>();
    if (!m.at("time_limit_s").is_null()) s.time_limit_ = m.at("time_limit_s").get<double>();
    const json& files = m.at("files");
    auto read_cases = [&](const json& list, std::vector<StudyCase>& into) {
      for (const json& c : list) {
        StudyCase sc;
        sc.id = c.at("id").get<std::string>();
        if (!ValidId(sc.id)) Bad(manifest_path, "case id '" + sc.id + "' is not valid");
        const auto images = c.at("images").get<std::vector<std::string>>();
        if (images.size() != 2) Bad(manifest_path, "case " + sc.id + " needs 2 images");
        for (int eye = 0; eye < 2; ++eye) {
          sc.image[eye] = images[eye];
          const std::filesystem::path full = ImagePath(dir, images[eye], manifest_path);
          if (!files.contains(images[eye]))
            Bad(manifest_path, "image '" + images[eye] + "' has no size and checksum");
          const std::string bytes =
              ReadRegularFile(full.string(), "reader image", kMaxTextFileBytes);
          const json& f = files.at(images[eye]);
          if (bytes.size() != f.at("bytes").get<uint64_t>() ||
              ChecksumHex(bytes) != f.at("checksum64").get<std::string>())
            Bad(manifest_path, "image '" + images[eye] +
                                   "' does not match its recorded size and checksum (damaged "
                                   "or replaced)");
        }
        if (!s.case_ids_.insert(sc.id).second)
          Bad(manifest_path, "case id '" + sc.id + "' is listed twice");
        into.push_back(sc);
      }
    };
    read_cases(m.at("cases"), s.cases_);
    read_cases(m.at("training"), s.training_);
    if (s.task_ == ReaderTask::kTwoAfc) {
      auto read_trials = [&](const json& list, std::vector<Trial>& into) {
        std::set<std::string> ids;
        for (const json& t : list) {
          Trial trial;
          trial.id = t.at("id").get<std::string>();
          if (!ValidId(trial.id) || !ids.insert(trial.id).second || s.case_ids_.count(trial.id))
            Bad(manifest_path, "trial id '" + trial.id + "' is not valid or not unique");
          const auto iv = t.at("intervals").get<std::vector<std::string>>();
          if (iv.size() != 2 || !s.case_ids_.count(iv[0]) || !s.case_ids_.count(iv[1]))
            Bad(manifest_path, "trial " + trial.id + " needs two listed cases");
          trial.interval = {iv[0], iv[1]};
          into.push_back(trial);
        }
      };
      read_trials(m.at("trials"), s.trials_);
      read_trials(m.at("training_trials"), s.training_trials_);
      if (s.trials_.empty()) Bad(manifest_path, "a 2AFC study with no trial");
    } else if (s.cases_.empty()) {
      Bad(manifest_path, "a study with no case");
    }
  } catch (const json::exception& e) {
    Bad(manifest_path, std::string("malformed manifest: ") + e.what());
  }
  s.manifest_text_ = m.dump();

  const std::filesystem::path truth_path = dir / "truth.json";
  const json t = ReadJsonFile(truth_path, "reader study truth");
  try {
    for (const auto* list : {&s.cases_, &s.training_})
      for (const StudyCase& c : *list) {
        const json& e = t.at("cases").at(c.id);
        const int truth = e.at("truth").get<int>();
        if (truth != 0 && truth != 1) Bad(truth_path, "case " + c.id + ": truth must be 0 or 1");
        s.truth_.cases[c.id] = truth;
        s.truth_.images[c.id] = e.at("image").get<std::string>();
      }
    for (const auto* list : {&s.trials_, &s.training_trials_})
      for (const Trial& tr : *list) {
        const int signal = t.at("trials").at(tr.id).at("signal_interval").get<int>();
        if (signal != 1 && signal != 2) Bad(truth_path, "trial " + tr.id + ": interval 1 or 2");
        if (s.truth_.cases.at(tr.interval[signal - 1]) != 1 ||
            s.truth_.cases.at(tr.interval[2 - signal]) != 0)
          Bad(truth_path, "trial " + tr.id + ": its intervals do not hold one present case");
        s.truth_.trials[tr.id] = signal;
      }
  } catch (const json::exception& e) {
    Bad(truth_path, std::string("missing or malformed truth: ") + e.what());
  }
  return s;
}

const StudyCase* ReaderStudy::FindCase(const std::string& id) const {
  for (const auto* list : {&cases_, &training_})
    for (const StudyCase& c : *list)
      if (c.id == id) return &c;
  return nullptr;
}

const Trial* ReaderStudy::FindTrial(const std::string& id) const {
  for (const auto* list : {&trials_, &training_trials_})
    for (const Trial& t : *list)
      if (t.id == id) return &t;
  return nullptr;
}

bool ReaderStudy::OnScale(double rating) const {
  if (!std::isfinite(rating) || rating != std::floor(rating)) return false;
  return scale_ == RatingScale::kFive ? rating >= 1 && rating <= 5 : rating >= 0 && rating <= 100;
}

}  // namespace stereobs::readers
