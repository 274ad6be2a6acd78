#include "stereobs/study/search.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "stereobs/core/check.h"
#include "stereobs/core/error.h"
#include "stereobs/core/parallel.h"
#include "stereobs/io/atomic_file.h"
#include "stereobs/io/stereo_images.h"
#include "stereobs/io/xlsx.h"
#include "stereobs/observer/observer_config.h"
#include "stereobs/observer/scanning.h"
#include "stereobs/stats/comparison.h"
#include "stereobs/study/comparisons.h"
#include "stereobs/study/detection.h"
#include "stereobs/study/results.h"
#include "stereobs/study/run.h"
#include "stereobs/study/study_config.h"

namespace stereobs::study {

namespace fs = std::filesystem;
using object::Hypothesis;

namespace {

// Appends each part to `s` in turn (text and numbers for the CSV files).
template <typename... Parts>
void Append(std::string& s, const Parts&... parts) {
  (s.append(parts), ...);
}

}  // namespace

void AddSearchKeys(Schema& s) {
  s.Float("search.lateral_extent", 4.0,
          "Search: the lesion's centre is uniform within this many voxels of the signal's "
          "nominal centre in x and in y (a square); 0 keeps it on the nominal column")
      .AtLeast(0);
  s.FloatList("search.depth_range", {-6.0, 6.0},
              "Search: the range of the lesion centre's depth around signal.depth, [near, far], "
              "voxels (negative: nearer the viewer); equal ends fix it")
      .Length(2);
  s.Float("search.lateral_step", 1.0, "Search: spacing of the candidate grid in x and y, voxels")
      .Above(0);
  s.Float("search.depth_step", 3.0, "Search: spacing of the candidate depths, voxels").Above(0);
  s.Float("search.lateral_tolerance", 0.0,
          "Search: a mark localizes the lesion when its lateral distance from the lesion's "
          "centre is at most this, voxels; 0: half signal.size, or the grid's half-diagonal "
          "when larger (docs/search.md)")
      .AtLeast(0);
  s.Float("search.depth_tolerance", 0.0,
          "Search: and (inputs that see depth: stereo, volume) when its depth error is at most "
          "this, voxels; 0: half signal.size, or half search.depth_step when larger")
      .AtLeast(0);
  s.FloatList("search.fpf", {0.05, 0.1, 0.2},
              "Search: the false-positive fractions at which the proportion of correct "
              "localizations (PCL) is reported")
      .AtLeast(0)
      .AtMost(1);
  s.Float("search.detection_fpf", 0.1,
          "Search: the errors of the marks are reported for the lesions detected at this "
          "false-positive fraction")
      .Above(0)
      .AtMost(1);
}

bool IsSearch(const Config& c) { return c.GetString("study.task") == "search"; }

SearchSettings ReadSearchSettings(const Config& c) {
  SearchSettings s;
  s.region.lateral = c.GetFloat("search.lateral_extent");
  const std::vector<double> depth = c.GetFloatList("search.depth_range");
  if (!(depth[0] <= depth[1])) c.Fail("search.depth_range", "must be [near, far] with near <= far");
  s.region.depth = {depth[0], depth[1]};
  s.lateral_step = c.GetFloat("search.lateral_step");
  s.depth_step = c.GetFloat("search.depth_step");
  const double half_size = c.GetFloat("signal.size") / 2;
  // The grid's farthest point from every candidate: a lesion there is still localizable.
  const double lateral_reach = s.region.lateral > 0 ? s.lateral_step * std::sqrt(0.5) : 0;
  const double depth_reach = s.region.depth[1] > s.region.depth[0] ? s.depth_step / 2 : 0;
  s.lateral_tolerance = c.GetFloat("search.lateral_tolerance");
  s.depth_tolerance = c.GetFloat("search.depth_tolerance");
  if (s.lateral_tolerance == 0) s.lateral_tolerance = std::max(half_size, lateral_reach);
  if (s.depth_tolerance == 0) s.depth_tolerance = std::max(half_size, depth_reach);
  if (s.lateral_tolerance < lateral_reach * (1 - 1e-12))
    c.Fail("search.lateral_tolerance",
           "is below " + FormatConfigValue(lateral_reach) +
               ", the distance from the grid's farthest lesions to their nearest candidate: "
               "no mark could localize them; raise it or lower search.lateral_step");
  if (s.depth_tolerance < depth_reach * (1 - 1e-12))
    c.Fail("search.depth_tolerance", "is below " + FormatConfigValue(depth_reach) +
                                         ", half search.depth_step: no mark could localize the "
                                         "lesions between two candidate depths");
  s.fpf = c.GetFloatList("search.fpf");
  s.detection_fpf = c.GetFloat("search.detection_fpf");
  s.confidence = c.GetFloat("observer.confidence");
  if (c.GetString("signal.type") == "none")
    c.Fail("signal.type", "the search task looks for a signal: give one");
  return s;
}

namespace {

enum Phase : size_t { kExample = 0, kTrain = 1, kNormalize = 2, kTest = 3 };

bool SeesDepth(observer::View v) {
  return v == observer::View::kStereo || v == observer::View::kVolume;
}

TaskPlan SearchPlan(const observer::ImageSplit& split, int64_t depths, int64_t bands) {
  TaskPlan plan;
  plan.phases.push_back({"example", bands, 1, 0, false, bands, true});
  plan.phases.push_back(
      {"train", split.train, observer::kTrainingGroup, 1 + depths, false, GroupsPerRound(), false});
  plan.phases.push_back(
      {"normalize", split.train, observer::kTrainingGroup, 1, true, GroupsPerRound(), false});
  plan.phases.push_back({"test", split.test, 1, 2, true, 256, true});
  plan.passes = {{"train", kExample, kNormalize},
                 {"normalize", kNormalize, kTest},
                 {"test", kTest, kTest + 1}};
  return plan;
}

// The number of candidate depths of a configuration, without building the grid's regions.
int64_t CandidateDepths(const SearchSettings& s) {
  return static_cast<int64_t>(
             std::floor((s.region.depth[1] - s.region.depth[0]) / s.depth_step + 1e-9)) +
         1;
}

struct ExampleUnit final : UnitResult {
  render::StereoPair band;
  void Write(ByteWriter& w) const override { WriteExampleBand(w, band); }
};

// A training group's moments at each candidate depth.
struct TrainUnit final : UnitResult {
  std::vector<observer::TrainingMoments> moments;
  void Write(ByteWriter& w) const override {
    for (const observer::TrainingMoments& m : moments) m.Write(w);
  }
};

struct NormalUnit final : UnitResult {
  observer::LocationMoments normal;
  void Write(ByteWriter& w) const override { normal.Write(w); }
};

// A test image's rating and mark of every observer, [observer][class][rating, mark] in a row.
struct TestUnit final : UnitResult {
  std::vector<double> row;
  void Write(ByteWriter& w) const override { w.PutArray(row.data(), row.size()); }
};

struct Templates : PhaseContext {
  std::vector<observer::TrainedObservers> trained;  // [depth]
};

struct Normalized final : Templates {
  observer::LocationMoments normal;
};

}  // namespace

// A search point's partial: the example, each depth's training moments, the normalization's
// moments and the test images' ratings and marks.
class SearchPartial final : public TaskPartial {
 public:
  explicit SearchPartial(const SearchPoint& point)
      : normal(point.pipeline().observers().size(), point.candidates().size()), point_(point) {
    for (int64_t d = 0; d < point.depths(); ++d) moments.emplace_back(point.pipeline().observers());
    const size_t n = point.pipeline().observers().size();
    ratings.assign(n, {});
    marks.assign(n, {});
  }
  int64_t tested() const {
    return phase > kTest ? point_.pipeline().split().test : (phase == kTest ? done : 0);
  }

  void WriteBody(ByteWriter& w) const override {
    const int64_t bands = point_.pipeline().example_bands();
    example.Write(w, phase > kExample ? bands : done, bands);
    for (const observer::TrainingMoments& m : moments) m.Write(w);
    normal.Write(w);
    for (size_t o = 0; o < ratings.size(); ++o)
      for (int h = 0; h < 2; ++h) {
        w.PutArray(ratings[o][h].data(), ratings[o][h].size());
        w.PutArray(marks[o][h].data(), marks[o][h].size());
      }
  }

  void ReadBody(ByteReader& r) override {
    example.Read(r, phase > kExample ? point_.pipeline().example_bands() : done, point_.pipeline());
    for (observer::TrainingMoments& m : moments) m.Read(r);
    normal.Read(r);
    const auto n = static_cast<size_t>(tested());
    for (size_t o = 0; o < ratings.size(); ++o)
      for (int h = 0; h < 2; ++h) {
        ratings[o][h] = r.GetArray<double>();
        marks[o][h] = r.GetArray<uint32_t>();
        if (ratings[o][h].size() != n || marks[o][h].size() != n)
          r.Fail("ratings of another number of test images");
        for (uint32_t m : marks[o][h])
          if (m >= point_.candidates().size()) r.Fail("a mark outside the candidate grid");
      }
  }

  ExampleState example;
  std::vector<observer::TrainingMoments> moments;  // [depth]
  observer::LocationMoments normal;
  std::vector<std::array<std::vector<double>, 2>> ratings;  // [observer][class][test]
  std::vector<std::array<std::vector<uint32_t>, 2>> marks;  // [observer][class][test]

 private:
  const SearchPoint& point_;
};

SearchPoint::SearchPoint(const Config& config, const ImageData& data)
    : config_(config),
      settings_(ReadSearchSettings(config)),
      pipeline_(config, data),
      seed_(static_cast<uint64_t>(config.GetInt("study.seed"))) {
  const Extent3 e = pipeline_.model().extent();
  object::CheckSearchRegion(config, e, settings_.region);
  nominal_ = pipeline_.model().signal()->Centre();
  candidates_ = object::CandidateGrid(nominal_, settings_.region, settings_.lateral_step,
                                      settings_.depth_step);
  const observer::ObserverSet& obs = pipeline_.observers();
  const render::RenderSetup& render = pipeline_.render();
  const int64_t roi_size = obs.settings().roi_size;
  const size_t per_depth = candidates_.size() / static_cast<size_t>(CandidateDepths(settings_));
  STEREOBS_CHECK_EQ(per_depth * static_cast<size_t>(CandidateDepths(settings_)),
                    candidates_.size());
  int64_t x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  for (size_t g = 0; g < candidates_.size(); ++g) {
    observer::EyeRegions eyes;
    try {
      eyes = observer::PlaceEyeRegions(roi_size, render.rig, VoxelToWorld(candidates_[g], e));
    } catch (const Error& err) {
      config.Fail(
          "search.lateral_extent",
          std::string("a candidate location's region of interest leaves the frame: ") + err.what());
    }
    rois_.push_back(eyes.roi);
    projections_.push_back(
        {eyes.signal_x[0], eyes.signal_y[0], eyes.signal_x[1], eyes.signal_y[1]});
    const render::PixelWindow& w = eyes.window;
    if (g == 0) {
      x0 = w.x0, y0 = w.y0, x1 = w.x0 + w.width, y1 = w.y0 + w.height;
    } else {
      x0 = std::min(x0, w.x0), y0 = std::min(y0, w.y0);
      x1 = std::max(x1, w.x0 + w.width), y1 = std::max(y1, w.y0 + w.height);
    }
    if (obs.NeedsVolume()) {
      try {
        cubes_.push_back(observer::CubeAround(candidates_[g], obs.settings().volume_roi_size, e));
      } catch (const Error& err) {
        config.Fail("observer.volume_roi_size", err.what());
      }
    }
    depth_of_.push_back(g / per_depth);
  }
  // Each depth trains at its candidate on the nominal column (the grid's centre of that depth).
  const size_t depths = candidates_.size() / per_depth;
  for (size_t d = 0; d < depths; ++d) {
    trained_at_.push_back(d * per_depth + per_depth / 2);
    const std::array<double, 3>& at = candidates_[trained_at_.back()];
    char value[3][64];
    std::snprintf(value[0], sizeof value[0], "signal.offset_x=%.17g",
                  config.GetFloat("signal.offset_x"));
    std::snprintf(value[1], sizeof value[1], "signal.offset_y=%.17g",
                  config.GetFloat("signal.offset_y"));
    std::snprintf(value[2], sizeof value[2], "signal.depth=%.17g",
                  config.GetFloat("signal.depth") + (at[2] - nominal_[2]));
    Config moved = config;
    for (const char* v : value) moved.Set(v);
    depth_models_.push_back(
        pipeline_.model().WithSignal(object::CreateSignal(moved, pipeline_.model().extent())));
  }
  window_ = {x0, y0, x1 - x0, y1 - y0};
  whole_volumes_ = !config.GetBool("study.region_only");
  if (pipeline_.full_frames()) {
    window_ = {0, 0, render.rig.params().width, render.rig.params().height};
    whole_volumes_ = true;
  }
  region_ = render.caster.Footprint(render.rig, window_, e);
  for (const observer::VoxelCube& c : cubes_) {
    const std::array<int64_t, 3> c0{c.i0, c.j0, c.k0};
    for (int a = 0; a < 3; ++a) {
      region_.lo[a] = std::min(region_.lo[a], c0[a]);
      region_.hi[a] = std::max(region_.hi[a], c0[a] + c.size);
    }
  }
  if (region_.empty()) whole_volumes_ = true;
  plan_ = SearchPlan(pipeline_.split(), static_cast<int64_t>(depths), pipeline_.example_bands());
}

std::array<double, 3> SearchPoint::Lesion(int64_t index) const {
  return object::SearchLocation(seed_, static_cast<uint32_t>(index), nominal_, settings_.region);
}

object::ObjectModel SearchPoint::PresentModel(int64_t index) const {
  return pipeline_.model().WithSignal(object::SearchSignal(
      config_, pipeline_.model().extent(), settings_.region, seed_, static_cast<uint32_t>(index)));
}

StudyPipeline::Shown SearchPoint::Show(const object::ObjectModel& model,
                                       const object::ImageKey& key) const {
  return pipeline_.Show(model, key, window_, whole_volumes_ ? nullptr : &region_, nullptr);
}

observer::ObserverInputs SearchPoint::InputsAt(const StudyPipeline::Shown& image, size_t g) const {
  observer::ObserverInputs in;
  in.left = observer::ExtractRoi(image.shown.left, rois_[g][0]);
  in.right = observer::ExtractRoi(image.shown.right, rois_[g][1]);
  if (pipeline_.observers().NeedsVolume())
    in.volume = observer::ExtractCube(image.volume, cubes_[g]);
  return in;
}

std::vector<std::vector<double>> SearchPoint::Statistics(
    const std::vector<observer::TrainedObservers>& trained, const object::ObjectModel& model,
    const object::ImageKey& key) const {
  const observer::ObserverSet& obs = pipeline_.observers();
  const StudyPipeline::Shown image = Show(model, key);
  const size_t n = obs.size();
  std::vector<std::vector<double>> t(n, std::vector<double>(candidates_.size()));
  for (size_t g = 0; g < candidates_.size(); ++g) {
    const observer::ObserverInputs in = InputsAt(image, g);
    const observer::TrainedObservers& at = trained[depth_of_[g]];
    // The internal noise: draw g n + o of the image's stream, one per observer and location
    // (with one candidate, the detection task's draw o).
    for (size_t o = 0; o < n; ++o) t[o][g] = at.StatisticOf(o, obs.Features(o, in), key, g * n + o);
  }
  return t;
}

std::unique_ptr<TaskPartial> SearchPoint::NewPartial() const {
  return std::make_unique<SearchPartial>(*this);
}

std::string SearchPoint::ContextBytes(size_t phase, const TaskPartial& folded) const {
  STEREOBS_CHECK(phase == kNormalize || phase == kTest);
  const auto& p = static_cast<const SearchPartial&>(folded);
  ByteWriter w;
  for (const observer::TrainingMoments& m : p.moments) m.Write(w);
  if (phase == kTest) p.normal.Write(w);
  return w.Take();
}

std::unique_ptr<PhaseContext> SearchPoint::MakeContext(size_t phase, std::string_view bytes) const {
  STEREOBS_CHECK(phase == kNormalize || phase == kTest);
  const observer::ObserverSet& obs = pipeline_.observers();
  ByteReader r(bytes, "the search's training");
  std::unique_ptr<Templates> t;
  Normalized* normalized = nullptr;
  if (phase == kTest) {
    auto n = std::make_unique<Normalized>();
    normalized = n.get();
    t = std::move(n);
  } else {
    t = std::make_unique<Templates>();
  }
  for (int64_t d = 0; d < depths(); ++d) {
    observer::TrainingMoments m(obs);
    m.Read(r);
    try {
      t->trained.emplace_back(obs, m);
    } catch (const Error& e) {
      throw Error("search, candidate depth " +
                  FormatConfigValue(candidates_[trained_at_[static_cast<size_t>(d)]][2]) + ": " +
                  e.what());
    }
  }
  if (normalized) {
    normalized->normal = observer::LocationMoments(obs.size(), candidates_.size());
    normalized->normal.Read(r);
  }
  r.ExpectEnd();
  return t;
}

std::vector<std::unique_ptr<UnitResult>> SearchPoint::Run(size_t phase, const PhaseContext* context,
                                                          const std::vector<int64_t>& units,
                                                          ProgressReporter* progress,
                                                          const std::atomic<bool>* stop) const {
  auto stopped = [&] { return stop && stop->load(); };
  const observer::ObserverSet& obs = pipeline_.observers();
  const int64_t train = pipeline_.split().train;
  std::vector<std::unique_ptr<UnitResult>> out(units.size());
  if (phase == kExample) {
    // Present image 0 with its lesion where the search put it, whole frames, a band a unit.
    const object::ObjectModel model = PresentModel(0);
    ParallelFor(0, static_cast<int64_t>(units.size()), [&](int64_t k) {
      if (stopped()) return;
      auto e = std::make_unique<ExampleUnit>();
      e->band =
          pipeline_.ExampleBand(model, {Hypothesis::kPresent, 0}, units[static_cast<size_t>(k)]);
      out[static_cast<size_t>(k)] = std::move(e);
    });
    if (stopped()) out.clear();
    return out;
  }
  ParallelFor(0, static_cast<int64_t>(units.size()), [&](int64_t k) {
    if (stopped()) return;
    const int64_t u = units[static_cast<size_t>(k)];
    if (phase == kTrain) {
      auto r = std::make_unique<TrainUnit>();
      for (int64_t d = 0; d < depths(); ++d) r->moments.emplace_back(obs);
      const int64_t first = u * observer::kTrainingGroup;
      const int64_t last = std::min(train, first + observer::kTrainingGroup);
      for (int64_t i = first; i < last && !stopped(); ++i) {
        const object::ImageKey absent{Hypothesis::kAbsent, static_cast<uint32_t>(i)};
        const object::ImageKey present{Hypothesis::kPresent, static_cast<uint32_t>(i)};
        const StudyPipeline::Shown a = Show(pipeline_.model(), absent);
        for (size_t d = 0; d < depth_models_.size(); ++d) {
          const size_t g = trained_at_[d];
          r->moments[d].Add(Hypothesis::kAbsent, InputsAt(a, g));
          r->moments[d].Add(Hypothesis::kPresent, InputsAt(Show(depth_models_[d], present), g));
        }
        if (progress) progress->Add(1 + depths());
      }
      out[static_cast<size_t>(k)] = std::move(r);
      return;
    }
    const auto* t = static_cast<const Templates*>(context);
    STEREOBS_CHECK(t);
    if (phase == kNormalize) {
      auto r = std::make_unique<NormalUnit>();
      r->normal = observer::LocationMoments(obs.size(), candidates_.size());
      const int64_t first = u * observer::kTrainingGroup;
      const int64_t last = std::min(train, first + observer::kTrainingGroup);
      for (int64_t i = first; i < last && !stopped(); ++i) {
        const std::vector<std::vector<double>> s = Statistics(
            t->trained, pipeline_.model(), {Hypothesis::kAbsent, static_cast<uint32_t>(i)});
        for (size_t o = 0; o < obs.size(); ++o) r->normal.Add(o, s[o]);
        if (progress) progress->Add(1);
      }
      out[static_cast<size_t>(k)] = std::move(r);
      return;
    }
    const auto& normal = static_cast<const Normalized*>(context)->normal;
    auto r = std::make_unique<TestUnit>();
    r->row.assign(4 * obs.size(), 0);
    const int64_t index = pipeline_.split().first_test + u;
    for (Hypothesis h : {Hypothesis::kAbsent, Hypothesis::kPresent}) {
      const object::ImageKey key{h, static_cast<uint32_t>(index)};
      const std::vector<std::vector<double>> s = Statistics(
          t->trained, h == Hypothesis::kPresent ? PresentModel(index) : pipeline_.model(), key);
      for (size_t o = 0; o < obs.size(); ++o) {
        const observer::ScanResult scan = observer::Scan(s[o], normal, o);
        r->row[4 * o + 2 * static_cast<size_t>(h)] = scan.rating;
        r->row[4 * o + 2 * static_cast<size_t>(h) + 1] = static_cast<double>(scan.mark);
      }
    }
    if (progress) progress->Add(2);
    out[static_cast<size_t>(k)] = std::move(r);
  });
  if (stopped()) out.clear();
  return out;
}

std::unique_ptr<UnitResult> SearchPoint::ReadUnit(size_t phase, ByteReader& r) const {
  const observer::ObserverSet& obs = pipeline_.observers();
  if (phase == kExample) {
    auto e = std::make_unique<ExampleUnit>();
    e->band = ReadExampleBand(r);
    return e;
  }
  if (phase == kTrain) {
    auto t = std::make_unique<TrainUnit>();
    for (int64_t d = 0; d < depths(); ++d) {
      t->moments.emplace_back(obs);
      t->moments.back().Read(r);
    }
    return t;
  }
  if (phase == kNormalize) {
    auto n = std::make_unique<NormalUnit>();
    n->normal = observer::LocationMoments(obs.size(), candidates_.size());
    n->normal.Read(r);
    return n;
  }
  auto t = std::make_unique<TestUnit>();
  t->row = r.GetArray<double>();
  if (t->row.size() != 4 * obs.size()) r.Fail("another number of observers");
  for (size_t k = 1; k < t->row.size(); k += 2)
    if (!(t->row[k] >= 0 && t->row[k] < static_cast<double>(candidates_.size())) ||
        t->row[k] != std::floor(t->row[k]))
      r.Fail("a mark outside the candidate grid");
  return t;
}

void SearchPoint::Fold(size_t phase, int64_t unit, const UnitResult& result,
                       TaskPartial& partial) const {
  auto& p = static_cast<SearchPartial&>(partial);
  if (phase == kExample) {
    p.example.Fold(pipeline_, {Hypothesis::kPresent, 0}, unit,
                   static_cast<const ExampleUnit&>(result).band);
  } else if (phase == kTrain) {
    const auto& t = static_cast<const TrainUnit&>(result);
    for (size_t d = 0; d < p.moments.size(); ++d) p.moments[d].Merge(t.moments[d]);
  } else if (phase == kNormalize) {
    p.normal.Merge(static_cast<const NormalUnit&>(result).normal);
  } else {
    const std::vector<double>& row = static_cast<const TestUnit&>(result).row;
    STEREOBS_CHECK_EQ(static_cast<int64_t>(p.ratings[0][0].size()), unit);
    for (size_t o = 0; o < p.ratings.size(); ++o)
      for (size_t h = 0; h < 2; ++h) {
        p.ratings[o][h].push_back(row[4 * o + 2 * h]);
        p.marks[o][h].push_back(static_cast<uint32_t>(row[4 * o + 2 * h + 1]));
      }
  }
}

namespace {

// The rating above which a fraction `fpf` of the absent ratings lie (at most): the
// ceil((1 - fpf) n)-th smallest absent rating; +inf below 1 / n.
double ThresholdAt(std::vector<double> absent, double fpf) {
  std::sort(absent.begin(), absent.end());
  const auto n = static_cast<double>(absent.size());
  const auto k = static_cast<size_t>(std::ceil((1 - fpf) * n - 1e-9));
  if (k == 0) return -HUGE_VAL;
  return absent[std::min(k, absent.size()) - 1];
}

}  // namespace

SearchResult SearchPoint::Result(const TaskPartial& partial) const {
  const auto& p = static_cast<const SearchPartial&>(partial);
  STEREOBS_CHECK(p.Complete(plan_));
  const SearchSettings& s = settings_;
  SearchResult result;
  result.settings = s;
  result.candidates = candidates_;
  result.projections = projections_;
  result.first_test = pipeline_.split().first_test;
  result.images = plan_.Images();
  result.depths = depths();
  result.example = p.example.pair;
  result.example_lesion = Lesion(0);
  const int64_t n_test = pipeline_.split().test;
  for (int64_t t = 0; t < n_test; ++t) result.truths.push_back(Lesion(result.first_test + t));
  const observer::ObserverSet& obs = pipeline_.observers();
  for (size_t o = 0; o < obs.size(); ++o) {
    SearchObserverResult r;
    r.spec = obs.spec(o);
    r.sees_depth = SeesDepth(r.spec.view);
    r.ratings = p.ratings[o];
    r.marks = p.marks[o];
    r.scores.absent = r.ratings[0];
    r.scores.present = r.ratings[1];
    r.lateral_scores = r.scores;
    const double threshold = ThresholdAt(r.ratings[0], s.detection_fpf);
    r.errors.threshold = threshold;
    int64_t lateral_ok = 0, depth_ok = 0;
    for (size_t t = 0; t < r.ratings[1].size(); ++t) {
      const std::array<double, 3>& truth = result.truths[t];
      const std::array<double, 3>& mark = candidates_[r.marks[1][t]];
      const double lateral = std::hypot(mark[0] - truth[0], mark[1] - truth[1]);
      const double depth = mark[2] - truth[2];
      const bool lat = lateral <= s.lateral_tolerance;
      const bool dep = std::fabs(depth) <= s.depth_tolerance;
      lateral_ok += lat;
      depth_ok += dep;
      r.scores.localized.push_back(lat && (dep || !r.sees_depth) ? 1 : 0);
      r.lateral_scores.localized.push_back(lat ? 1 : 0);
      if (r.ratings[1][t] > threshold) {
        r.errors.lateral.push_back(lateral);
        r.errors.depth.push_back(depth);
      }
    }
    const auto n1 = static_cast<double>(r.ratings[1].size());
    r.lateral_correct = static_cast<double>(lateral_ok) / n1;
    r.depth_correct = static_cast<double>(depth_ok) / n1;
    r.lroc_lateral = stats::LrocArea(r.lateral_scores, s.confidence);
    r.lroc = stats::LrocArea(r.scores, s.confidence);
    r.roc = stats::EstimateAuc(r.ratings[1], r.ratings[0], s.confidence);
    r.afroc = stats::AfrocArea(r.scores, s.confidence);
    r.lroc_curve = stats::LrocCurve(r.scores);
    for (double f : s.fpf) r.pcl.push_back(stats::CorrectLocalizationAt(r.lroc_curve, f));
    r.pcl_all = stats::CorrectLocalizationAt(r.lroc_curve, 1.0);
    result.observers.push_back(std::move(r));
  }
  return result;
}

std::unique_ptr<PointRecord> SearchPoint::Finish(const TaskPartial& partial) const {
  return std::make_unique<SearchRecord>(Result(partial));
}

void SearchPoint::CheckMemory(int threads, uint64_t extra) const {
  // The detection pipeline's needs, with the search window's frames and region in place of the
  // detection ROIs' (the rays' footprint grows with the window), and each depth's moments.
  const double frames = static_cast<double>(window_.width * window_.height);
  const double roi = static_cast<double>(pipeline_.roi()[0].size * pipeline_.roi()[0].size);
  const uint64_t per_image =
      static_cast<uint64_t>(std::max(1.0, frames / (4 * roi))) * pipeline_.MemoryNeeded(1) / 8;
  uint64_t moments = 0;
  const observer::ObserverSet& obs = pipeline_.observers();
  for (size_t o = 0; o < obs.size(); ++o) {
    const auto d = static_cast<uint64_t>(obs.Dimension(o));
    moments += 2 * (d * d + d) * 8;
  }
  moments *= static_cast<uint64_t>(depths()) * static_cast<uint64_t>(GroupsPerRound() + 1);
  pipeline_.CheckMemory(threads,
                        extra + moments + static_cast<uint64_t>(std::max(threads, 1)) * per_image);
}

SearchResult RunSearch(const Config& config, ProgressReporter* progress,
                       const std::atomic<bool>* stop) {
  const SearchPoint task(config);
  LocalCommunicator local;
  std::unique_ptr<TaskPartial> state = task.NewPartial();
  if (!AdvancePoint(task, local, *state, {progress, stop, {}, 0}))
    throw Error("the search was stopped");
  return task.Result(*state);
}

namespace {

struct Summary {
  double mean = 0, rms = 0, median = 0;
  size_t n = 0;
};

Summary Summarize(std::vector<double> v) {
  Summary s;
  s.n = v.size();
  if (v.empty()) return s;
  double sum = 0, squares = 0;
  for (double x : v) {
    sum += x;
    squares += x * x;
  }
  s.mean = sum / static_cast<double>(v.size());
  s.rms = std::sqrt(squares / static_cast<double>(v.size()));
  std::sort(v.begin(), v.end());
  const size_t m = v.size() / 2;
  s.median = v.size() % 2 ? v[m] : (v[m - 1] + v[m]) / 2;
  return s;
}

nlohmann::json SummaryJson(const Summary& s) {
  if (s.n == 0) return {{"n", 0}};
  return {{"n", s.n}, {"mean", s.mean}, {"rms", s.rms}, {"median", s.median}};
}

nlohmann::json AreaJson(const stats::AucEstimate& a) {
  return {{"area", a.auc},
          {"standard_error", std::sqrt(std::max(0.0, a.variance))},
          {"ci", {a.ci_low, a.ci_high}}};
}

std::string CaseId(int h, int64_t index) {
  return std::string(h ? "present_" : "absent_") + std::to_string(index);
}

// The ratings and marks of every observer, one row per test image.
std::string RatingsCsv(const SearchResult& r) {
  std::string csv = "case,truth,lesion_x,lesion_y,lesion_z";
  for (const SearchObserverResult& o : r.observers)
    for (const char* column : {"_rating", "_mark", "_mark_x", "_mark_y", "_mark_z", "_localized"})
      Append(csv, ",", o.spec.name, column);
  csv += '\n';
  const size_t n = r.truths.size();
  for (int h = 0; h < 2; ++h)
    for (size_t t = 0; t < n; ++t) {
      csv += CaseId(h, r.first_test + static_cast<int64_t>(t)) + "," + std::to_string(h);
      for (int a = 0; a < 3; ++a) Append(csv, ",", (h ? CsvNumber(r.truths[t][a]) : std::string()));
      for (const SearchObserverResult& o : r.observers) {
        const uint32_t g = o.marks[h][t];
        Append(csv, ",", CsvNumber(o.ratings[h][t]), ",", std::to_string(g));
        for (int a = 0; a < 3; ++a) Append(csv, ",", CsvNumber(r.candidates[g][a]));
        Append(csv, ",", (h ? std::to_string(o.scores.localized[t]) : std::string()));
      }
      csv += '\n';
    }
  return csv;
}

// iMRMC's input for the ROC part (the highest rating of each image): readers are the observers'
// kinds, modalities their inputs (as the detection task writes it).
std::string RatingsImrmc(const SearchResult& r, size_t index) {
  std::vector<std::string> readers, modalities;
  for (const SearchObserverResult& o : r.observers) {
    const std::string kind = o.spec.kind->name(), view = observer::ViewName(o.spec.view);
    if (std::find(readers.begin(), readers.end(), kind) == readers.end()) readers.push_back(kind);
    if (std::find(modalities.begin(), modalities.end(), view) == modalities.end())
      modalities.push_back(view);
  }
  const size_t n = r.truths.size();
  std::string s = "stereobs " STEREOBS_VERSION
                  ": the search ratings (highest normalized "
                  "statistic of each image) of point " +
                  std::to_string(index) +
                  "; readers are the model observers' kinds, modalities their inputs\n";
  s += "N0=" + std::to_string(n) + "\nN1=" + std::to_string(n) +
       "\nNR=" + std::to_string(readers.size()) + "\nNM=" + std::to_string(modalities.size()) +
       "\n\nBEGIN DATA:\n";
  for (int h = 0; h < 2; ++h)
    for (size_t t = 0; t < n; ++t)
      s += "-1," + CaseId(h, r.first_test + static_cast<int64_t>(t)) + ",0," + std::to_string(h) +
           "\n";
  for (const SearchObserverResult& o : r.observers)
    for (int h = 0; h < 2; ++h)
      for (size_t t = 0; t < n; ++t)
        s += o.spec.kind->name() + "," + CaseId(h, r.first_test + static_cast<int64_t>(t)) + "," +
             observer::ViewName(o.spec.view) + "," + CsvNumber(o.ratings[h][t]) + "\n";
  return s;
}

// RJafroc's LROC workbook (DfReadDataFile(file, newExcelFileFormat = TRUE, lrocForcedMark =
// TRUE)): a fully crossed design of the observer kinds (readers) that read every one of the
// modalities (inputs) stereo, left and right that the list has; the others are left out.
std::vector<io::Sheet> RjafrocSheets(const SearchResult& r, std::vector<std::string>* readers_out,
                                     std::vector<std::string>* modalities_out) {
  std::vector<std::string> modalities;
  for (const char* view : {"stereo", "left", "right"})
    for (const SearchObserverResult& o : r.observers)
      if (observer::ViewName(o.spec.view) == view &&
          std::find(modalities.begin(), modalities.end(), view) == modalities.end())
        modalities.push_back(view);
  auto find = [&](const std::string& kind, const std::string& view) -> const SearchObserverResult* {
    for (const SearchObserverResult& o : r.observers)
      if (o.spec.kind->name() == kind && observer::ViewName(o.spec.view) == view) return &o;
    return nullptr;
  };
  std::vector<std::string> readers;
  for (const SearchObserverResult& o : r.observers) {
    const std::string kind = o.spec.kind->name();
    if (std::find(readers.begin(), readers.end(), kind) != readers.end()) continue;
    bool all = !modalities.empty();
    for (const std::string& m : modalities) all = all && find(kind, m);
    if (all) readers.push_back(kind);
  }
  if (readers_out) *readers_out = readers;
  if (modalities_out) *modalities_out = modalities;
  std::string reader_list, modality_list;
  for (size_t j = 0; j < readers.size(); ++j) Append(reader_list, j ? ", " : "", std::to_string(j));
  for (size_t i = 0; i < modalities.size(); ++i)
    Append(modality_list, i ? ", " : "", std::to_string(i));
  const size_t n = r.truths.size();
  // Cases 1 .. n are the absent test images, n + 1 .. 2n the present ones (one lesion each).
  io::Sheet truth{"Truth",
                  {{"CaseID", "LesionID", "Weight", "ReaderID", "ModalityID", "Paradigm"}}};
  for (int h = 0; h < 2; ++h)
    for (size_t t = 0; t < n; ++t) {
      std::vector<io::Cell> row = {static_cast<double>(h * n + t + 1), static_cast<double>(h),
                                   static_cast<double>(h), reader_list, modality_list};
      if (h == 0 && t == 0) row.emplace_back(std::string("LROC"));
      if (h == 0 && t == 1) row.emplace_back(std::string("crossed"));
      truth.rows.push_back(std::move(row));
    }
  io::Sheet fp{"FP", {{"ReaderID", "ModalityID", "CaseID", "FP_Rating"}}};
  io::Sheet tp{"TP", {{"ReaderID", "ModalityID", "CaseID", "LesionID", "TP_Rating"}}};
  for (size_t j = 0; j < readers.size(); ++j)
    for (size_t i = 0; i < modalities.size(); ++i) {
      const SearchObserverResult& o = *find(readers[j], modalities[i]);
      for (int h = 0; h < 2; ++h)
        for (size_t t = 0; t < n; ++t) {
          const auto id = static_cast<double>(h * n + t + 1);
          if (h == 1 && o.scores.localized[t])
            tp.rows.push_back({std::to_string(j), std::to_string(i), id, 1.0, o.ratings[h][t]});
          else
            fp.rows.push_back({std::to_string(j), std::to_string(i), id, o.ratings[h][t]});
        }
    }
  return {truth, fp, tp};
}

}  // namespace

void SearchRecord::Check() const {
  for (const SearchObserverResult& o : result_.observers)
    for (double v : {o.lroc.auc, o.roc.auc, o.afroc.auc, o.pcl_all, o.lroc.ci_low, o.lroc.ci_high,
                     o.afroc.ci_low, o.afroc.ci_high})
      if (!std::isfinite(v))
        throw Error("observer " + o.spec.name + ": a search figure of merit is not finite");
}

nlohmann::json SearchRecord::Write(const fs::path& dir, const std::string& name, size_t index,
                                   const SweepPoint&, const Config&) const {
  const fs::path pdir = dir / name;
  const SearchResult& r = result_;
  const SearchSettings& s = r.settings;
  io::WriteTextFile((pdir / "search_ratings.csv").string(), RatingsCsv(r));
  io::WriteTextFile((pdir / "search_ratings.imrmc").string(), RatingsImrmc(r, index));
  std::vector<std::string> readers, modalities;
  const std::vector<io::Sheet> sheets = RjafrocSheets(r, &readers, &modalities);
  const bool rjafroc = !readers.empty();
  if (rjafroc) io::WriteXlsx((pdir / "search_lroc.xlsx").string(), sheets);
  std::string candidates = "candidate,x,y,z,left_px,left_py,right_px,right_py\n";
  for (size_t g = 0; g < r.candidates.size(); ++g) {
    candidates += std::to_string(g);
    for (double v : r.candidates[g]) Append(candidates, ",", CsvNumber(v));
    for (double v : r.projections[g]) Append(candidates, ",", CsvNumber(v));
    candidates += '\n';
  }
  io::WriteTextFile((pdir / "candidates.csv").string(), candidates);
  std::string curves = "observer,fpf,tpf\n";
  for (const SearchObserverResult& o : r.observers)
    for (size_t k = 0; k < o.lroc_curve.fpf.size(); ++k)
      curves += o.spec.name + "," + CsvNumber(o.lroc_curve.fpf[k]) + "," +
                CsvNumber(o.lroc_curve.tpf[k]) + "\n";
  io::WriteTextFile((pdir / "lroc.csv").string(), curves);
  std::string errors = "observer,lateral_error,depth_error\n";
  for (const SearchObserverResult& o : r.observers)
    for (size_t k = 0; k < o.errors.lateral.size(); ++k)
      errors += o.spec.name + "," + CsvNumber(o.errors.lateral[k]) + "," +
                CsvNumber(o.errors.depth[k]) + "\n";
  io::WriteTextFile((pdir / "mark_errors.csv").string(), errors);
  io::WriteStereoPngs((pdir / "example_").string(), r.example.shown.left, r.example.shown.right,
                      r.example.png_scale, r.example.png_offset);

  nlohmann::json observers = nlohmann::json::array();
  for (const SearchObserverResult& o : r.observers) {
    nlohmann::json pcl = nlohmann::json::array();
    for (size_t k = 0; k < s.fpf.size(); ++k) pcl.push_back({{"fpf", s.fpf[k]}, {"pcl", o.pcl[k]}});
    observers.push_back(
        {{"name", o.spec.name},
         {"kind", o.spec.kind->name()},
         {"input", observer::ViewName(o.spec.view)},
         {"localized_in_depth", o.sees_depth},
         {"lroc", AreaJson(o.lroc)},
         {"lroc_lateral", AreaJson(o.lroc_lateral)},
         {"roc", AreaJson(o.roc)},
         {"afroc", AreaJson(o.afroc)},
         {"pcl", pcl},
         {"pcl_all", o.pcl_all},
         {"lateral_correct", o.lateral_correct},
         {"depth_correct", o.depth_correct},
         {"detected",
          {{"fpf", s.detection_fpf},
           {"threshold", std::isfinite(o.errors.threshold) ? nlohmann::json(o.errors.threshold)
                                                           : nlohmann::json(nullptr)},
           {"lesions", o.errors.lateral.size()},
           {"lateral_error", SummaryJson(Summarize(o.errors.lateral))},
           {"depth_error", SummaryJson(Summarize(o.errors.depth))}}}});
  }
  nlohmann::json entry = {
      {"search",
       {{"lateral_extent", s.region.lateral},
        {"depth_range", {s.region.depth[0], s.region.depth[1]}},
        {"lateral_step", s.lateral_step},
        {"depth_step", s.depth_step},
        {"lateral_tolerance", s.lateral_tolerance},
        {"depth_tolerance", s.depth_tolerance},
        {"candidates", r.candidates.size()},
        {"candidate_depths", r.depths},
        {"test_images_per_class", r.truths.size()},
        {"confidence", s.confidence}}},
      {"observers", observers},
      {"files",
       {{"ratings", name + "/search_ratings.csv"},
        {"imrmc", name + "/search_ratings.imrmc"},
        {"candidates", name + "/candidates.csv"},
        {"lroc_curves", name + "/lroc.csv"},
        {"mark_errors", name + "/mark_errors.csv"}}},
      {"example",
       {{"left", name + "/example_left.png"},
        {"right", name + "/example_right.png"},
        {"side_by_side_cross", name + "/example_side_by_side_cross.png"},
        {"side_by_side_parallel", name + "/example_side_by_side_parallel.png"},
        {"anaglyph", name + "/example_anaglyph.png"},
        {"lesion", {r.example_lesion[0], r.example_lesion[1], r.example_lesion[2]}},
        {"png_scale", r.example.png_scale},
        {"units", r.example.units}}}};
  if (rjafroc)
    entry["files"]["rjafroc"] = {
        {"file", name + "/search_lroc.xlsx"}, {"readers", readers}, {"modalities", modalities}};
  return entry;
}

std::vector<std::string> SearchRecord::TableRows(size_t index, const SweepPoint& point) const {
  std::vector<std::string> rows;
  const std::string label = PointLabel(point);
  for (const SearchObserverResult& o : result_.observers) {
    std::string row = std::to_string(index);
    for (const auto& [key, value] : point) Append(row, ",", CsvNumber(value));
    Append(row, ",\"", label, "\",", o.spec.name);
    for (double v : {o.lroc.auc, o.lroc.ci_low, o.lroc.ci_high, o.roc.auc, o.roc.ci_low,
                     o.roc.ci_high, o.afroc.auc, o.afroc.ci_low, o.afroc.ci_high,
                     o.lroc_lateral.auc, o.lroc_lateral.ci_low, o.lroc_lateral.ci_high, o.pcl_all})
      Append(row, ",", CsvNumber(v));
    for (double v : o.pcl) Append(row, ",", CsvNumber(v));
    Append(row, ",", CsvNumber(o.lateral_correct), ",", CsvNumber(o.depth_correct), ",",
           std::to_string(o.errors.lateral.size()));
    const Summary lateral = Summarize(o.errors.lateral), depth = Summarize(o.errors.depth);
    Append(row, ",", lateral.n ? CsvNumber(lateral.rms) : std::string(), ",",
           depth.n ? CsvNumber(depth.rms) : std::string(), "\n");
    rows.push_back(std::move(row));
  }
  return rows;
}

std::string SearchRecord::ConsoleTable(const SweepPoint& point) const {
  const SearchResult& r = result_;
  std::string out;
  const std::string label = PointLabel(point);
  if (!label.empty()) out += label + "\n";
  char line[320];
  std::snprintf(line, sizeof line,
                "  %zu candidates (%lld depths), tolerance %.3g lateral, %.3g "
                "depth (voxels)\n",
                r.candidates.size(), static_cast<long long>(r.depths), r.settings.lateral_tolerance,
                r.settings.depth_tolerance);
  out += line;
  std::snprintf(line, sizeof line, "  %-18s %-24s %-7s %-7s %-7s %-9s %-9s %s\n", "observer",
                "LROC area [CI]", "lateral", "ROC", "AFROC", "PCL(1)", "depth ok",
                "depth RMS (detected)");
  out += line;
  for (const SearchObserverResult& o : r.observers) {
    char lroc[64], depth_ok[16], rms[32];
    std::snprintf(lroc, sizeof lroc, "%.3f [%.3f, %.3f]", o.lroc.auc, o.lroc.ci_low,
                  o.lroc.ci_high);
    std::snprintf(depth_ok, sizeof depth_ok, "%.3f%s", o.depth_correct, o.sees_depth ? "" : "*");
    const Summary depth = Summarize(o.errors.depth);
    if (depth.n)
      std::snprintf(rms, sizeof rms, "%.2f (%zu)", depth.rms, depth.n);
    else
      std::snprintf(rms, sizeof rms, "- (0)");
    std::snprintf(line, sizeof line, "  %-18s %-24s %-7.3f %-7.3f %-7.3f %-9.3f %-9s %s\n",
                  o.spec.name.c_str(), lroc, o.lroc_lateral.auc, o.roc.auc, o.afroc.auc, o.pcl_all,
                  depth_ok, rms);
    out += line;
  }
  out +=
      "  (LROC area: localized laterally and, for the stereo pair and the volume, in depth; "
      "lateral: every input scored laterally alone. * one eye's image is scored "
      "laterally only)\n";
  return out;
}

SearchComparisons::SearchComparisons(const Config& config)
    : points_(config.SweepPoints()),
      reference_(StudyComparisons(config).reference()),
      confidence_(config.GetFloat("observer.confidence")) {}

size_t SearchComparisons::AddPoint(size_t index, const SweepPoint& point,
                                   const PointRecord& record) {
  const SearchResult& r = dynamic_cast<const SearchRecord&>(record).result();
  const size_t first = comparisons_.size();
  Finished f;
  f.point = point;
  for (const SearchObserverResult& o : r.observers) {
    f.names.push_back(o.spec.name);
    f.scores.push_back(o.scores);
    f.sees_depth.push_back(o.sees_depth);
  }
  // Within the point: each kind's stereo pair against each eye, on the same images.
  for (size_t a = 0; a < r.observers.size(); ++a)
    for (size_t b = 0; b < r.observers.size(); ++b) {
      const SearchObserverResult &x = r.observers[a], &y = r.observers[b];
      if (x.spec.view != observer::View::kStereo || x.spec.kind != y.spec.kind ||
          (y.spec.view != observer::View::kLeft && y.spec.view != observer::View::kRight))
        continue;
      SearchComparison c;
      c.kind = "observers";
      c.scored = "lateral";
      c.point = c.other_point = index;
      c.observer = x.spec.name;
      c.other_observer = y.spec.name;
      // Both scored on lateral localization: the eye has no depth to be scored on.
      c.lroc = stats::LrocAreaDifference(x.lateral_scores, y.lateral_scores, true, confidence_);
      c.roc = stats::AucDifference({&x.ratings[1], &x.ratings[0]}, {&y.ratings[1], &y.ratings[0]},
                                   true, confidence_);
      comparisons_.push_back(std::move(c));
    }
  if (index == reference_) {
    reference_point_ = f;
    for (auto& [k, waiting] : waiting_) Compare(k, waiting);
    waiting_.clear();
  } else if (reference_point_) {
    Compare(index, f);
  } else {
    waiting_.emplace(index, std::move(f));
  }
  Adjust();
  return first;
}

void SearchComparisons::Compare(size_t index, const Finished& f) {
  const Finished& ref = *reference_point_;
  bool paired = true;
  for (size_t i = 0; i < f.point.size(); ++i)
    if (f.point[i].second != ref.point[i].second && !KeepsImagesPaired(f.point[i].first))
      paired = false;
  for (size_t a = 0; a < f.names.size(); ++a)
    for (size_t b = 0; b < ref.names.size(); ++b) {
      if (f.names[a] != ref.names[b]) continue;
      const stats::SearchScores &x = f.scores[a], &y = ref.scores[b];
      const bool same =
          paired && x.present.size() == y.present.size() && x.absent.size() == y.absent.size();
      SearchComparison c;
      c.kind = "points";
      c.scored = f.sees_depth[a] ? "lateral and depth" : "lateral";
      c.point = index;
      c.other_point = reference_;
      c.observer = c.other_observer = f.names[a];
      c.paired = same;
      c.lroc = stats::LrocAreaDifference(x, y, same, confidence_);
      c.roc =
          stats::AucDifference({&x.present, &x.absent}, {&y.present, &y.absent}, same, confidence_);
      comparisons_.push_back(std::move(c));
    }
}

void SearchComparisons::Adjust() {
  std::vector<double> p;
  for (const SearchComparison& c : comparisons_) p.push_back(c.lroc.p_value);
  const std::vector<double> holm = stats::HolmAdjusted(p);
  for (size_t k = 0; k < comparisons_.size(); ++k) comparisons_[k].lroc_adjusted_p = holm[k];
}

namespace {

nlohmann::json DifferenceJson(const stats::Difference& d) {
  return {{"difference", d.estimate},
          {"standard_error", d.standard_error},
          {"ci", {d.ci_low, d.ci_high}},
          {"p_value", d.p_value},
          {"paired", d.paired}};
}

}  // namespace

nlohmann::json SearchComparisons::ToJson() const {
  nlohmann::json within = nlohmann::json::array(), between = nlohmann::json::array();
  for (const SearchComparison& c : comparisons_) {
    nlohmann::json j = {{"point", c.point},
                        {"lroc_area", DifferenceJson(c.lroc)},
                        {"roc_area", DifferenceJson(c.roc)},
                        {"lroc_p_holm", c.lroc_adjusted_p},
                        {"localization_scored", c.scored}};
    if (c.kind == "observers") {
      j["a"] = c.observer;
      j["b"] = c.other_observer;
      within.push_back(j);
    } else {
      j["reference_point"] = c.other_point;
      j["observer"] = c.observer;
      between.push_back(j);
    }
  }
  return {{"within_points", within},
          {"between_points", between},
          {"hypotheses", comparisons_.size()},
          {"adjustment", "holm (LROC area differences)"}};
}

std::string SearchComparisons::ToCsv() const {
  std::string csv =
      "kind,point,other_point,observer,other_observer,paired,localization_scored,lroc_difference,"
      "lroc_ci_low,"
      "lroc_ci_high,lroc_p,lroc_p_holm,roc_difference,roc_ci_low,roc_ci_high,roc_p\n";
  for (const SearchComparison& c : comparisons_) {
    csv += c.kind + "," + std::to_string(c.point) + "," + std::to_string(c.other_point) + "," +
           c.observer + "," + c.other_observer + "," + (c.paired ? "1" : "0") + ",\"" + c.scored +
           "\"";
    for (double v : {c.lroc.estimate, c.lroc.ci_low, c.lroc.ci_high, c.lroc.p_value,
                     c.lroc_adjusted_p, c.roc.estimate, c.roc.ci_low, c.roc.ci_high, c.roc.p_value})
      Append(csv, ",", CsvNumber(v));
    csv += '\n';
  }
  return csv;
}

std::string SearchComparisons::Format(size_t first) const {
  std::string out;
  for (size_t k = first; k < comparisons_.size(); ++k) {
    const SearchComparison& c = comparisons_[k];
    char line[320];
    if (c.kind == "observers")
      std::snprintf(line, sizeof line,
                    "  %s - %s: lateral LROC area %+.3f [%+.3f, %+.3f], p = %.3g; ROC area "
                    "%+.3f\n",
                    c.observer.c_str(), c.other_observer.c_str(), c.lroc.estimate, c.lroc.ci_low,
                    c.lroc.ci_high, c.lroc.p_value, c.roc.estimate);
    else
      std::snprintf(line, sizeof line,
                    "  %s, point %zu - point %zu: LROC area %+.3f [%+.3f, %+.3f], p = %.3g%s\n",
                    c.observer.c_str(), c.point, c.other_point, c.lroc.estimate, c.lroc.ci_low,
                    c.lroc.ci_high, c.lroc.p_value, c.paired ? "" : " (unpaired)");
    out += line;
  }
  return out;
}

namespace {

class SearchKind final : public Task {
 public:
  std::string name() const override { return "search"; }
  TaskPlan Plan(const Config& c) const override {
    return SearchPlan(PlannedSplit(c), CandidateDepths(ReadSearchSettings(c)), ExampleBands(c));
  }
  void Check(const Config& c) const override { SearchPoint check(c); }
  std::unique_ptr<PointTask> Build(const Config& c, ImageData data) const override {
    return std::make_unique<SearchPoint>(c, data);
  }
  std::unique_ptr<TaskComparisons> NewComparisons(const Config& c) const override {
    return std::make_unique<SearchComparisons>(c);
  }
  std::string TableFile() const override { return "search.csv"; }
  std::string TableHeader(const Config& c) const override {
    std::string csv = "point,";
    for (const Sweep& s : c.sweeps()) csv += s.key + ",";
    csv +=
        "parameters,observer,lroc_area,lroc_ci_low,lroc_ci_high,roc_area,roc_ci_low,roc_ci_high,"
        "afroc_area,afroc_ci_low,afroc_ci_high,lroc_lateral_area,lroc_lateral_ci_low,"
        "lroc_lateral_ci_high,pcl_all";
    for (double f : c.GetFloatList("search.fpf")) csv += ",pcl_at_" + CsvNumber(f);
    return csv +
           ",lateral_correct,depth_correct,detected,lateral_rms_detected,depth_rms_detected\n";
  }
  nlohmann::json TaskJson() const override { return "search"; }
};

}  // namespace

const Task& SearchTask() {
  static const SearchKind kind;
  return kind;
}

}  // namespace stereobs::study
