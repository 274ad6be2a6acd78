#include "stereobs/study/estimation.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "stereobs/core/check.h"
#include "stereobs/core/error.h"
#include "stereobs/core/parallel.h"
#include "stereobs/core/random.h"
#include "stereobs/io/atomic_file.h"
#include "stereobs/io/config_json.h"
#include "stereobs/io/npy.h"
#include "stereobs/object/object_config.h"
#include "stereobs/stats/moments.h"
#include "stereobs/study/comparisons.h"
#include "stereobs/study/pipeline.h"
#include "stereobs/study/results.h"
#include "stereobs/study/run.h"
#include "stereobs/study/study_config.h"

namespace stereobs::study {
namespace {

const std::vector<std::string> kViews = {"stereo", "left", "right", "volume"};

Eigen::VectorXd ViewOf(const observer::ObserverInputs& in, const std::string& view) {
  if (view == "left") return in.left;
  if (view == "right") return in.right;
  if (view == "volume") return in.volume;
  Eigen::VectorXd both(in.left.size() + in.right.size());
  both << in.left, in.right;
  return both;
}

// The signal parameters of one image as a sweep point of the configuration.
SweepPoint AtValues(const EstimationSettings& s, const std::vector<double>& theta) {
  SweepPoint point;
  for (size_t k = 0; k < s.parameters.size(); ++k)
    point.emplace_back(s.parameters[k].key, theta[k]);
  return point;
}

}  // namespace

void AddEstimationKeys(Schema& s) {
  s.String("study.task", "detection",
           "detection: is there a signal? (SNR, AUC); estimation: where is it in depth? "
           "(Fisher information, Cramer-Rao bounds, estimators: docs/estimation.md); search: "
           "is it there, and where? (LROC, localization: docs/search.md)")
      .OneOf({"detection", "estimation", "search"});
  s.FloatList("estimation.depth_range", {8.0, 16.0},
              "Estimation: the range of the signal's depth, voxels; each image draws its depth "
              "uniformly in it, and the bound is computed at estimation.points depths across it")
      .Length(2);
  s.FloatList("estimation.offset_x_range", {-1.0, 1.0},
              "Estimation: the range of the signal's lateral offset (a nuisance parameter), "
              "voxels; equal ends fix it")
      .Length(2);
  s.FloatList("estimation.amplitude_range", {},
              "Estimation: the range of the signal's amplitude (a nuisance parameter), gray "
              "levels; empty or equal ends fix it (empty: signal.amplitude)");
  s.Int("estimation.points", 5, "Estimation: reference depths at which the bound is computed")
      .AtLeast(2)
      .AtMost(50);
  s.Int("estimation.images_per_point", 1000,
        "Estimation: images at each reference depth (covariance and finite differences)")
      .AtLeast(4)
      .AtMost(10000000);
  s.Int("estimation.train_images", 2000,
        "Estimation: images with random parameters that train the linear estimator")
      .AtLeast(4)
      .AtMost(10000000);
  s.Int("estimation.test_images", 1000,
        "Estimation: held-out images with random parameters that test both estimators")
      .AtLeast(2)
      .AtMost(10000000);
  s.Float("estimation.step", 0.25,
          "Estimation: step h of the finite differences (voxels for depth and offset, gray "
          "levels for amplitude); the bound is the same at h and h / 4 (docs/estimation.md)")
      .Above(0);
  s.StringList("estimation.views", {"stereo", "left", "right", "volume"},
               "Estimation: the inputs whose information and estimators are computed")
      .OneOf(kViews);
}

bool IsEstimation(const Config& c) { return c.GetString("study.task") == "estimation"; }

EstimationSettings ReadEstimationSettings(const Config& c) {
  EstimationSettings s;
  const int64_t n = c.GetInt("volume.size");
  s.step = c.GetFloat("estimation.step");
  auto range = [&](const char* name, const char* key, const char* range_key, double fixed,
                   bool always) {
    std::vector<double> r = c.GetFloatList(range_key);
    if (r.empty()) r = {fixed, fixed};
    if (r.size() != 2 || !(r[0] <= r[1])) c.Fail(range_key, "must be [low, high] with low <= high");
    if (always || r[0] < r[1]) s.parameters.push_back({name, key, r[0], r[1]});
    return r;
  };
  const std::vector<double> depth =
      range("depth", "signal.depth", "estimation.depth_range", 0, true);
  if (!(depth[0] < depth[1])) c.Fail("estimation.depth_range", "must have low < high");
  if (!(depth[0] - s.step > 0 && depth[1] + s.step < static_cast<double>(n)))
    c.Fail("estimation.depth_range",
           "with the step h = " + FormatConfigValue(s.step) +
               ", depths from low - h to high + h must lie inside the volume (0, " +
               std::to_string(n) + ")");
  const std::vector<double> offset =
      range("offset_x", "signal.offset_x", "estimation.offset_x_range", 0, false);
  if (!(std::max(std::fabs(offset[0]), std::fabs(offset[1])) + s.step < static_cast<double>(n) / 2))
    c.Fail("estimation.offset_x_range", "offsets +- h must lie inside the volume");
  range("amplitude", "signal.amplitude", "estimation.amplitude_range",
        c.GetFloat("signal.amplitude"), false);
  const std::string& type = c.GetString("signal.type");
  if (type == "none")
    c.Fail("signal.type", "the estimation task estimates a signal's parameters: give one");
  // The bound is a derivative of the mean image: a signal whose voxels switch on and off as it
  // moves has none, and its finite differences depend on the step.
  if ((type == "sphere" || type == "cube") && c.GetString("signal.sampling") == "centre")
    c.Fail("signal.sampling",
           "a " + type +
               " sampled at voxel centres has no derivative in depth (its voxels switch on and "
               "off as it moves, so the Fisher information would depend on estimation.step); "
               "set signal.sampling = \"partial_volume\", or signal.type = \"gaussian\"");
  s.views = c.GetStringList("estimation.views");
  if (s.views.empty()) c.Fail("estimation.views", "name at least one input");
  for (size_t a = 0; a < s.views.size(); ++a)
    for (size_t b = 0; b < a; ++b)
      if (s.views[a] == s.views[b])
        c.Fail("estimation.views", "names '" + s.views[a] + "' twice: name each input once");
  s.points = c.GetInt("estimation.points");
  s.images_per_point = c.GetInt("estimation.images_per_point");
  s.train = c.GetInt("estimation.train_images");
  s.test = c.GetInt("estimation.test_images");
  s.confidence = c.GetFloat("observer.confidence");
  return s;
}

std::vector<size_t> EndModels(const EstimationSettings& s) {
  std::vector<size_t> at(s.parameters.size(), 0);
  size_t next = 1 + 2 * s.parameters.size();
  for (size_t k = 1; k < s.parameters.size(); ++k) {
    // Within a part in 1e9 of h, the ends are the finite differences' images.
    if (std::fabs(s.parameters[k].half_width() - s.step) <= 1e-9 * s.step) {
      at[k] = 1 + 2 * k;
    } else {
      at[k] = next;
      next += 2;
    }
  }
  return at;
}

size_t ModelsPerReferenceImage(const EstimationSettings& s) {
  size_t n = 1 + 2 * s.parameters.size();
  const std::vector<size_t> ends = EndModels(s);
  for (size_t k = 1; k < s.parameters.size(); ++k) n += ends[k] != 1 + 2 * k ? 2 : 0;
  return n;
}

int64_t EstimationImages(const Config& c) {
  const EstimationSettings s = ReadEstimationSettings(c);
  return s.points * s.images_per_point * static_cast<int64_t>(ModelsPerReferenceImage(s)) +
         s.train + s.test;
}

namespace {

// The centre of each parameter's range, where the observers read.
std::vector<double> Centre(const EstimationSettings& s) {
  std::vector<double> centre;
  for (const EstimationParameter& p : s.parameters) centre.push_back(p.centre());
  return centre;
}

// The volume input needs a volume observer: it places the voxel cube.
void CheckVolumeView(const Config& config, const EstimationSettings& s,
                     const StudyPipeline& pipeline) {
  if (!pipeline.observers().NeedsVolume())
    for (const std::string& v : s.views)
      if (v == "volume")
        config.Fail("estimation.views",
                    "the volume input needs a volume observer in observer.list (it places the "
                    "voxel cube), e.g. hotelling:volume");
}

}  // namespace

namespace {

// Each input's image counts against its dimension.
void CheckCounts(const Config& config, const EstimationSettings& s, const StudyPipeline& pipeline) {
  const observer::ObserverSettings& o = pipeline.observers().settings();
  const auto m = static_cast<int64_t>(s.parameters.size());
  for (const std::string& view : s.views) {
    const int64_t roi = o.roi_size * o.roi_size;
    const int64_t p = view == "volume"   ? o.volume_roi_size * o.volume_roi_size * o.volume_roi_size
                      : view == "stereo" ? 2 * roi
                                         : roi;
    const std::string what = "the " + view + " input's " + std::to_string(p) + " " +
                             (view == "volume" ? "voxels" : "pixels");
    if (s.images_per_point < p + 3)
      config.Fail("estimation.images_per_point",
                  "the Fisher information of " + what + " needs a covariance from more than " +
                      std::to_string(p + 2) + " images at each reference depth, it has " +
                      std::to_string(s.images_per_point) + "; raise it to at least " +
                      std::to_string(p + 3) +
                      " (many more for a tight interval) or shrink observer.roi_size");
    if (s.train < p + m + 2)
      config.Fail("estimation.train_images",
                  "the linear estimator of " + what + " and " + std::to_string(m) +
                      " parameters needs more than " + std::to_string(p + m + 1) +
                      " training images, it has " + std::to_string(s.train) +
                      "; raise it to at least " + std::to_string(p + m + 2) +
                      " or shrink observer.roi_size");
  }
}

}  // namespace

void CheckEstimation(const Config& config) { EstimationPoint check(config); }

namespace {

enum Phase : size_t { kReference = 0, kTrain = 1, kTest = 2 };

// Reference images rendered per round and rank, then folded in index order.
constexpr int64_t kBatch = 32;

void WriteMatrices(ByteWriter& w, const std::vector<Eigen::MatrixXd>& ms) {
  w.Put<uint64_t>(ms.size());
  for (const Eigen::MatrixXd& m : ms) w.PutMatrix(m);
}

// An image's inputs: [setting][view], the settings of its phase (the reference parameters and
// their finite differences; one for a random draw).
struct ImageUnit final : UnitResult {
  std::vector<std::vector<Eigen::VectorXd>> x;
  void Write(ByteWriter& w) const override {
    w.Put<uint64_t>(x.size());
    for (const auto& per_view : x) {
      w.Put<uint64_t>(per_view.size());
      for (const Eigen::VectorXd& v : per_view) w.PutVector(v);
    }
  }
};

// A test image's estimates of depth, [view][linear, ml] in a row.
struct EstimatesUnit final : UnitResult {
  std::vector<double> row;
  void Write(ByteWriter& w) const override { w.PutArray(row.data(), row.size()); }
};

struct Estimators final : PhaseContext {
  std::vector<stats::LinearEstimator> wiener;
  std::vector<stats::MaximumLikelihoodEstimator> ml;
};

}  // namespace

// The estimation point's partial: for the reference depths done, each input's Fisher
// information and mean model reference (the reductions of its images, the images themselves
// dropped); the moments of the depth in progress; the training images' joint moments and
// residuals from the mean model; the test images' estimates.
class EstimationPartial final : public TaskPartial {
 public:
  explicit EstimationPartial(const EstimationPoint& point) : point_(point) {
    const size_t views = point.settings().views.size();
    plug_in.resize(views);
    corrected.resize(views);
    references.resize(views);
    reference_scatter.resize(views);
    images.resize(views);
    derivatives.resize(views);
    sides.resize(views);
    joint.resize(views);
    residuals.resize(views);
    wiener_estimates.resize(views);
    ml_estimates.resize(views);
    truths.resize(point.settings().parameters.size());
  }

  // Reference depths reduced so far.
  size_t depths() const {
    const auto n = point_.settings().images_per_point;
    if (phase > kReference) return static_cast<size_t>(point_.settings().points);
    return static_cast<size_t>(done / n);
  }
  // The depth in progress holds images.
  bool in_depth() const { return phase == kReference && done % point_.settings().images_per_point; }
  bool trained() const { return phase > kTrain || (phase == kTrain && done > 0); }

  void WriteBody(ByteWriter& w) const override {
    const size_t views = plug_in.size();
    for (size_t v = 0; v < views; ++v) {
      WriteMatrices(w, plug_in[v]);
      WriteMatrices(w, corrected[v]);
      w.Put<uint64_t>(references[v].size());
      for (const stats::SmoothMeanModel::Reference& r : references[v]) {
        w.PutVector(r.mean);
        w.PutMatrix(r.slope);
        w.PutMatrix(r.curvature);
        w.PutMatrix(r.third);
      }
      w.PutMatrix(reference_scatter[v]);
      if (in_depth()) {
        images[v].Write(w);
        derivatives[v].Write(w);
        w.Put<uint64_t>(sides[v].size());
        for (const auto& side : sides[v]) {
          w.PutVector(side[0]);
          w.PutVector(side[1]);
        }
      }
      if (trained()) {
        joint[v].Write(w);
        residuals[v].Write(w);
      }
      w.PutArray(wiener_estimates[v].data(), wiener_estimates[v].size());
      w.PutArray(ml_estimates[v].data(), ml_estimates[v].size());
    }
    for (const std::vector<double>& t : truths) w.PutArray(t.data(), t.size());
  }

  void ReadBody(ByteReader& r) override {
    const size_t views = plug_in.size(), m = truths.size();
    const size_t depths_done = depths();
    auto matrices = [&](std::vector<Eigen::MatrixXd>& out) {
      const uint64_t n = r.Get<uint64_t>();
      if (n != depths_done) r.Fail("another number of reference depths");
      out.clear();
      for (uint64_t k = 0; k < n; ++k) out.push_back(r.GetMatrix());
    };
    const int64_t tested = phase > kTest ? point_.settings().test : (phase == kTest ? done : 0);
    for (size_t v = 0; v < views; ++v) {
      matrices(plug_in[v]);
      matrices(corrected[v]);
      if (r.Get<uint64_t>() != depths_done) r.Fail("another number of references");
      references[v].clear();
      for (size_t k = 0; k < depths_done; ++k) {
        stats::SmoothMeanModel::Reference ref;
        ref.mean = r.GetVector();
        ref.slope = r.GetMatrix();
        ref.curvature = r.GetMatrix();
        ref.third = r.GetMatrix();
        references[v].push_back(std::move(ref));
      }
      reference_scatter[v] = r.GetMatrix();
      const auto pv = static_cast<Eigen::Index>(point_.Dimension(v));
      const auto mi = static_cast<Eigen::Index>(m);
      if (in_depth()) {
        images[v] = stats::ClassMoments(pv);
        derivatives[v] = stats::ClassMoments(pv * mi);
        images[v].Read(r);
        derivatives[v].Read(r);
        if (r.Get<uint64_t>() != m) r.Fail("another number of parameters");
        sides[v].assign(m, {});
        for (auto& side : sides[v]) {
          side[0] = r.GetVector();
          side[1] = r.GetVector();
        }
      }
      if (trained()) {
        joint[v] = stats::ClassMoments(mi + pv);
        residuals[v] = stats::ClassMoments(pv);
        joint[v].Read(r);
        residuals[v].Read(r);
      }
      wiener_estimates[v] = r.GetArray<double>();
      ml_estimates[v] = r.GetArray<double>();
      if (static_cast<int64_t>(wiener_estimates[v].size()) != tested ||
          static_cast<int64_t>(ml_estimates[v].size()) != tested)
        r.Fail("estimates of another number of test images");
    }
    for (std::vector<double>& t : truths) {
      t = r.GetArray<double>();
      if (static_cast<int64_t>(t.size()) != tested) r.Fail("truths of another number of images");
    }
    mean_models.clear();
  }

  // The mean models of every input, from the references (once all depths are done).
  const std::vector<stats::SmoothMeanModel>& MeanModels() const {
    if (mean_models.empty())
      for (size_t v = 0; v < references.size(); ++v)
        mean_models.emplace_back(point_.reference_depths(), references[v], point_.centre());
    return mean_models;
  }

  // [view][reference depth]
  std::vector<std::vector<Eigen::MatrixXd>> plug_in, corrected;
  std::vector<std::vector<stats::SmoothMeanModel::Reference>> references;
  std::vector<Eigen::MatrixXd> reference_scatter;  // summed over the depths
  // The depth in progress: [view]; sides [view][k]: the sums of the images at nuisance k's
  // range ends, (+ end) - (- end) and (+ end) + (- end).
  std::vector<stats::ClassMoments> images, derivatives;
  std::vector<std::vector<std::array<Eigen::VectorXd, 2>>> sides;
  std::vector<stats::ClassMoments> joint, residuals;                // [view]
  std::vector<std::vector<double>> wiener_estimates, ml_estimates;  // [view][test image]
  std::vector<std::vector<double>> truths;                          // [parameter][test image]

 private:
  const EstimationPoint& point_;
  mutable std::vector<stats::SmoothMeanModel> mean_models;
};

EstimationPoint::EstimationPoint(const Config& config, const ImageData& data)
    : config_(config),
      settings_(ReadEstimationSettings(config)),
      centre_(Centre(settings_)),
      // The observers read where the signal is at the centre of its ranges.
      pipeline_(config.AtPoint(AtValues(settings_, centre_)), data),
      seed_(static_cast<uint64_t>(config.GetInt("study.seed"))) {
  CheckVolumeView(config, settings_, pipeline_);
  CheckCounts(config, settings_, pipeline_);
  const EstimationSettings& s = settings_;
  const size_t m = s.parameters.size();
  for (int64_t j = 0; j < s.points; ++j) {
    std::vector<double> theta = centre_;
    theta[0] = s.parameters[0].lo + (s.parameters[0].hi - s.parameters[0].lo) *
                                        static_cast<double>(j) / static_cast<double>(s.points - 1);
    reference_depths_.push_back(theta[0]);
    if (!data.read) continue;
    std::vector<object::ObjectModel> models = {ModelAt(theta)};
    for (size_t k = 0; k < m; ++k)
      for (double sign : {1.0, -1.0}) {
        std::vector<double> t = theta;
        t[k] += sign * s.step;
        models.push_back(ModelAt(t));
      }
    // The mean model needs each nuisance across its range: the images at its ends too, unless
    // they are the +- h ones already.
    const std::vector<size_t> ends = EndModels(s);
    for (size_t k = 1; k < m; ++k)
      if (ends[k] != 1 + 2 * k)
        for (double sign : {1.0, -1.0}) {
          std::vector<double> t = theta;
          t[k] += sign * s.parameters[k].half_width();
          models.push_back(ModelAt(t));
        }
    STEREOBS_CHECK_EQ(models.size(), ModelsPerReferenceImage(s));
    reference_models_.push_back(pipeline_.PrepareSignals(std::move(models)));
  }
  plan_ = EstimationPlan(s);
}

object::ObjectModel EstimationPoint::ModelAt(const std::vector<double>& theta) const {
  return pipeline_.model().WithSignal(object::CreateSignal(
      config_.AtPoint(AtValues(settings_, theta)), pipeline_.model().extent()));
}

std::vector<double> EstimationPoint::Draw(int64_t index) const {
  const RandomStream stream{seed_, Stream::kEstimationDraws, 0, static_cast<uint32_t>(index)};
  const size_t m = settings_.parameters.size();
  std::vector<double> theta(m);
  for (size_t k = 0; k < m; ++k)
    theta[k] = settings_.parameters[k].lo +
               (settings_.parameters[k].hi - settings_.parameters[k].lo) * stream.UniformAt(k);
  return theta;
}

TaskPlan EstimationPlan(const EstimationSettings& s) {
  TaskPlan plan;
  const auto models = static_cast<int64_t>(ModelsPerReferenceImage(s));
  plan.phases.push_back(
      {"reference", s.points * s.images_per_point, 1, models, false, kBatch, true});
  plan.phases.push_back({"train", s.train, 1, 1, false, kBatch, true});
  plan.phases.push_back({"test", s.test, 1, 1, true, kBatch, true});
  plan.passes = {{"train", kReference, kTest}, {"test", kTest, kTest + 1}};
  return plan;
}

std::unique_ptr<TaskPartial> EstimationPoint::NewPartial() const {
  return std::make_unique<EstimationPartial>(*this);
}

std::string EstimationPoint::ContextBytes(size_t phase, const TaskPartial& folded) const {
  STEREOBS_CHECK_EQ(phase, size_t{kTest});
  ByteWriter w;
  folded.Write(w);
  return w.Take();
}

std::unique_ptr<PhaseContext> EstimationPoint::MakeContext(size_t phase,
                                                           std::string_view bytes) const {
  STEREOBS_CHECK_EQ(phase, size_t{kTest});
  EstimationPartial p(*this);
  ByteReader r(bytes, "the estimation's training");
  p.Read(r, plan_);
  r.ExpectEnd();
  const EstimationSettings& s = settings_;
  const auto m = static_cast<int>(s.parameters.size());
  std::vector<std::pair<double, double>> ranges;
  for (const EstimationParameter& q : s.parameters) ranges.emplace_back(q.lo, q.hi);
  auto e = std::make_unique<Estimators>();
  for (size_t v = 0; v < s.views.size(); ++v) {
    try {
      e->wiener.push_back(
          stats::TrainLinearEstimator(p.joint[v].mean(), p.joint[v].Covariance(), m));
      // The reference depths' scatters, averaged: they share their backgrounds, so together
      // they count as the N - 1 degrees of freedom of one depth.
      e->ml.emplace_back(
          p.MeanModels()[v], ranges,
          (p.residuals[v].scatter() + p.reference_scatter[v] / static_cast<double>(s.points)) /
              static_cast<double>(MlDof()));
    } catch (const Error& err) {
      throw Error("estimation, input '" + s.views[v] + "': " + err.what() +
                  "; raise estimation.train_images or shrink observer.roi_size");
    }
  }
  return e;
}

int64_t EstimationPoint::Dimension(size_t v) const {
  const observer::ObserverSettings& o = pipeline_.observers().settings();
  const std::string& view = settings_.views[v];
  const int64_t roi = o.roi_size * o.roi_size;
  if (view == "volume") return o.volume_roi_size * o.volume_roi_size * o.volume_roi_size;
  return view == "stereo" ? 2 * roi : roi;
}

int64_t EstimationPoint::MlDof() const {
  return (settings_.train - 1) + (settings_.images_per_point - 1);
}

std::vector<std::unique_ptr<UnitResult>> EstimationPoint::Run(size_t phase,
                                                              const PhaseContext* context,
                                                              const std::vector<int64_t>& units,
                                                              ProgressReporter* progress,
                                                              const std::atomic<bool>* stop) const {
  const EstimationSettings& s = settings_;
  auto views = [&](const observer::ObserverInputs& in) {
    std::vector<Eigen::VectorXd> per_view;
    for (const std::string& view : s.views) per_view.push_back(ViewOf(in, view));
    return per_view;
  };
  auto key_of = [](int64_t image) {
    return object::ImageKey{object::Hypothesis::kPresent, static_cast<uint32_t>(image)};
  };
  auto views_of = [&](const object::ObjectModel& model, int64_t image) {
    return views(pipeline_.InputsOf(model, key_of(image)));
  };
  const int64_t first_train = s.images_per_point, first_test = first_train + s.train;
  std::vector<std::unique_ptr<UnitResult>> out(units.size());
  auto stopped = [&] { return stop && stop->load(); };
  ParallelFor(0, static_cast<int64_t>(units.size()), [&](int64_t k) {
    if (stopped()) return;
    const int64_t u = units[static_cast<size_t>(k)];
    if (phase == kTest) {
      const auto* e = static_cast<const Estimators*>(context);
      STEREOBS_CHECK(e);
      const std::vector<Eigen::VectorXd> x =
          views_of(ModelAt(Draw(first_test + u)), first_test + u);
      auto r = std::make_unique<EstimatesUnit>();
      for (size_t v = 0; v < x.size(); ++v) {
        r->row.push_back(e->wiener[v](x[v])[0]);
        r->row.push_back(e->ml[v](x[v])[0]);
      }
      out[static_cast<size_t>(k)] = std::move(r);
      if (progress) progress->Add(1);
      return;
    }
    auto r = std::make_unique<ImageUnit>();
    if (phase == kReference) {
      const auto j = static_cast<size_t>(u / s.images_per_point);
      const int64_t image = u % s.images_per_point;
      // One background for the image at every setting: only the signal differs.
      for (const observer::ObserverInputs& in :
           pipeline_.InputsOfSignals(reference_models_[j], key_of(image)))
        r->x.push_back(views(in));
    } else {
      r->x.push_back(views_of(ModelAt(Draw(first_train + u)), first_train + u));
    }
    if (progress) progress->Add(static_cast<int64_t>(r->x.size()));
    out[static_cast<size_t>(k)] = std::move(r);
  });
  if (stopped()) out.clear();
  return out;
}

std::unique_ptr<UnitResult> EstimationPoint::ReadUnit(size_t phase, ByteReader& r) const {
  const size_t views = settings_.views.size();
  if (phase == kTest) {
    auto e = std::make_unique<EstimatesUnit>();
    e->row = r.GetArray<double>();
    if (e->row.size() != 2 * views) r.Fail("estimates of another number of inputs");
    return e;
  }
  auto u = std::make_unique<ImageUnit>();
  const uint64_t settings = r.Get<uint64_t>();
  const uint64_t expected = phase == kReference ? ModelsPerReferenceImage(settings_) : 1;
  if (settings != expected) r.Fail("an image of another number of settings");
  for (uint64_t k = 0; k < settings; ++k) {
    if (r.Get<uint64_t>() != views) r.Fail("an image of another number of inputs");
    std::vector<Eigen::VectorXd> per_view;
    for (size_t v = 0; v < views; ++v) per_view.push_back(r.GetVector());
    u->x.push_back(std::move(per_view));
  }
  return u;
}

void EstimationPoint::Fold(size_t phase, int64_t unit, const UnitResult& result,
                           TaskPartial& partial) const {
  auto& p = static_cast<EstimationPartial&>(partial);
  const EstimationSettings& s = settings_;
  const size_t m = s.parameters.size(), views = s.views.size();
  if (phase == kTest) {
    const std::vector<double>& row = static_cast<const EstimatesUnit&>(result).row;
    const std::vector<double> theta = Draw(s.images_per_point + s.train + unit);
    for (size_t k = 0; k < m; ++k) p.truths[k].push_back(theta[k]);
    for (size_t v = 0; v < views; ++v) {
      p.wiener_estimates[v].push_back(row[2 * v]);
      p.ml_estimates[v].push_back(row[2 * v + 1]);
    }
    return;
  }
  const std::vector<std::vector<Eigen::VectorXd>>& x = static_cast<const ImageUnit&>(result).x;
  if (phase == kTrain) {
    const std::vector<double> theta = Draw(s.images_per_point + unit);
    const Eigen::VectorXd t =
        Eigen::Map<const Eigen::VectorXd>(theta.data(), static_cast<Eigen::Index>(theta.size()));
    const std::vector<stats::SmoothMeanModel>& mean_models = p.MeanModels();
    for (size_t v = 0; v < views; ++v) {
      const Eigen::Index p_v = x[0][v].size();
      if (unit == 0) {
        p.joint[v] = stats::ClassMoments(static_cast<Eigen::Index>(m) + p_v);
        p.residuals[v] = stats::ClassMoments(p_v);
      }
      Eigen::VectorXd z(static_cast<Eigen::Index>(m) + p_v);
      for (size_t k = 0; k < m; ++k) z[static_cast<Eigen::Index>(k)] = theta[k];
      z.tail(p_v) = x[0][v];
      p.joint[v].Add(z);
      p.residuals[v].Add(x[0][v] - mean_models[v].Mean(t));
    }
    return;
  }
  // A reference image: its views at the reference parameters, the finite differences in each
  // parameter and the nuisances' range ends.
  const int64_t image = unit % s.images_per_point;
  const auto j = static_cast<size_t>(unit / s.images_per_point);
  const double h = s.step;
  const std::vector<size_t> ends = EndModels(s);
  for (size_t v = 0; v < views; ++v) {
    const Eigen::Index pv = x[0][v].size();
    if (image == 0) {
      p.images[v] = stats::ClassMoments(pv);
      p.derivatives[v] = stats::ClassMoments(pv * static_cast<Eigen::Index>(m));
      p.sides[v].assign(m, {Eigen::VectorXd::Zero(pv), Eigen::VectorXd::Zero(pv)});
    }
    p.images[v].Add(x[0][v]);
    Eigen::VectorXd d(pv * static_cast<Eigen::Index>(m));
    for (size_t k = 0; k < m; ++k) {
      d.segment(static_cast<Eigen::Index>(k) * pv, pv) =
          (x[1 + 2 * k][v] - x[2 + 2 * k][v]) / (2 * h);
      if (k > 0) {
        p.sides[v][k][0] += x[ends[k]][v] - x[ends[k] + 1][v];
        p.sides[v][k][1] += x[ends[k]][v] + x[ends[k] + 1][v];
      }
    }
    p.derivatives[v].AddInParallel(d);  // the fold runs on one thread
  }
  if (image + 1 < s.images_per_point) return;
  // The depth's last image: its bound and its reference of the mean model, and the images'
  // moments dropped.
  const auto n = static_cast<double>(s.images_per_point);
  for (size_t v = 0; v < views; ++v) {
    const Eigen::Index pv = p.images[v].dimension();
    const Eigen::MatrixXd d_mean = Eigen::Map<const Eigen::MatrixXd>(
        p.derivatives[v].mean().data(), pv, static_cast<Eigen::Index>(m));
    std::vector<std::vector<Eigen::MatrixXd>> scatter(m, std::vector<Eigen::MatrixXd>(m));
    for (size_t a = 0; a < m; ++a)
      for (size_t b = 0; b < m; ++b)
        scatter[a][b] = p.derivatives[v].scatter().block(static_cast<Eigen::Index>(a) * pv,
                                                         static_cast<Eigen::Index>(b) * pv, pv, pv);
    try {
      const stats::FisherInformation f =
          stats::FisherFromImages(d_mean, scatter, s.images_per_point, p.images[v].Covariance(),
                                  s.images_per_point - 1, s.confidence);
      p.plug_in[v].push_back(f.plug_in());
      p.corrected[v].push_back(f.corrected());
    } catch (const Error& e) {
      throw Error("estimation, input '" + s.views[v] + "' at depth " +
                  FormatConfigValue(reference_depths_[j]) + ": " + e.what() +
                  "; raise estimation.images_per_point or shrink observer.roi_size");
    }
    if (p.reference_scatter[v].size() == 0) p.reference_scatter[v] = Eigen::MatrixXd::Zero(pv, pv);
    p.reference_scatter[v] += p.images[v].scatter();
    stats::SmoothMeanModel::Reference ref;
    ref.mean = p.images[v].mean();
    ref.slope = d_mean;
    // The cubic through the means at the range ends u = +- w with the slope D at the centre:
    // C = (mu(w) + mu(-w) - 2 mu) / w^2, E = 3 (mu(w) - mu(-w) - 2 w D) / w^3.
    ref.curvature = Eigen::MatrixXd::Zero(pv, static_cast<Eigen::Index>(m));
    ref.third = Eigen::MatrixXd::Zero(pv, static_cast<Eigen::Index>(m));
    for (size_t k = 1; k < m; ++k) {
      const auto col = static_cast<Eigen::Index>(k);
      const double w = s.parameters[k].half_width();
      ref.curvature.col(col) = (p.sides[v][k][1] / n - 2 * ref.mean) / (w * w);
      ref.third.col(col) = 3 * (p.sides[v][k][0] / n - 2 * w * d_mean.col(col)) / (w * w * w);
    }
    p.references[v].push_back(std::move(ref));
    p.images[v] = stats::ClassMoments(0);
    p.derivatives[v] = stats::ClassMoments(0);
    p.sides[v].clear();
  }
}

EstimationResult EstimationPoint::Result(const TaskPartial& partial) const {
  const auto& p = static_cast<const EstimationPartial&>(partial);
  STEREOBS_CHECK(p.Complete(plan_));
  const EstimationSettings& s = settings_;
  const size_t views = s.views.size();
  EstimationResult result;
  for (const EstimationParameter& q : s.parameters) result.parameters.push_back(q.name);
  result.reference_depths = reference_depths_;
  result.confidence = s.confidence;
  result.images = plan_.Images();
  result.truths = p.truths;
  std::vector<std::vector<stats::FisherInformation>> fisher(views);
  result.views.resize(views);
  for (size_t v = 0; v < views; ++v) {
    ViewEstimation& out = result.views[v];
    out.view = s.views[v];
    out.dimension = p.references[v].front().mean.size();
    for (size_t j = 0; j < p.plug_in[v].size(); ++j) {
      const stats::FisherInformation f(p.plug_in[v][j], p.corrected[v][j], s.images_per_point - 1,
                                       out.dimension, s.confidence);
      out.depth_alone.push_back(f.Alone(0));
      out.depth_marginal.push_back(f.Marginal(0));
      out.information.push_back(f.corrected());
      fisher[v].push_back(f);
    }
    out.ml_dof = MlDof();
    out.wiener_estimates = p.wiener_estimates[v];
    out.ml_estimates = p.ml_estimates[v];
  }
  // The stereo pair's bound against each eye's, depth by depth.
  for (size_t e = 0; e < views; ++e)
    for (size_t st = 0; st < views; ++st)
      if (s.views[st] == "stereo" && (s.views[e] == "left" || s.views[e] == "right")) {
        StereoGain gain;
        gain.eye = s.views[e];
        for (size_t j = 0; j < fisher[st].size(); ++j)
          gain.by_depth.push_back(
              stats::MarginalBoundRatio(fisher[st][j], fisher[e][j], 0, s.confidence));
        result.stereo_gain.push_back(std::move(gain));
      }
  const std::vector<double>& depth = result.truths[0];
  for (ViewEstimation& out : result.views) {
    out.wiener = stats::ErrorOf(out.wiener_estimates, depth);
    out.ml = stats::ErrorOf(out.ml_estimates, depth);
    // By the reference depth nearest each image's true depth.
    const size_t points = result.reference_depths.size();
    std::vector<std::vector<double>> we(points), se(points), truth(points);
    for (size_t i = 0; i < depth.size(); ++i) {
      size_t nearest = 0;
      for (size_t j = 1; j < points; ++j)
        if (std::fabs(depth[i] - result.reference_depths[j]) <
            std::fabs(depth[i] - result.reference_depths[nearest]))
          nearest = j;
      we[nearest].push_back(out.wiener_estimates[i]);
      se[nearest].push_back(out.ml_estimates[i]);
      truth[nearest].push_back(depth[i]);
    }
    for (size_t j = 0; j < points; ++j) {
      out.wiener_by_depth.push_back(stats::ErrorOf(we[j], truth[j]));
      out.ml_by_depth.push_back(stats::ErrorOf(se[j], truth[j]));
    }
  }
  return result;
}

std::unique_ptr<PointRecord> EstimationPoint::Finish(const TaskPartial& partial) const {
  return std::make_unique<EstimationRecord>(Result(partial));
}

void EstimationPoint::CheckMemory(int threads, uint64_t extra) const {
  pipeline_.CheckMemory(threads, extra);
}

EstimationResult RunEstimation(const Config& config, ProgressReporter* progress,
                               const std::atomic<bool>* stop) {
  const EstimationPoint task(config);
  LocalCommunicator local;
  std::unique_ptr<TaskPartial> state = task.NewPartial();
  if (!AdvancePoint(task, local, *state, {progress, stop, {}, 0})) {
    EstimationResult r;
    r.complete = false;
    return r;
  }
  return task.Result(*state);
}

double Efficiency(const ViewEstimation& v, size_t j) {
  const stats::CramerRaoBound& b = v.depth_marginal[j];
  const stats::EstimationError& e = v.ml_by_depth[j];
  if (!b.bounded || e.n < 2 || !(e.rmse > 0)) return 0;
  return b.variance / (e.rmse * e.rmse);
}

namespace {

// "1.234 [1.100, 1.400]", with "inf" for an open upper end, or `missing` when not defined.
std::string IntervalText(bool defined, const char* missing, double value, double low, double high,
                         bool high_unbounded) {
  char text[64];
  if (!defined)
    std::snprintf(text, sizeof text, "%s", missing);
  else if (high_unbounded)
    std::snprintf(text, sizeof text, "%.3f [%.3f, inf]", value, low);
  else
    std::snprintf(text, sizeof text, "%.3f [%.3f, %.3f]", value, low, high);
  return text;
}

std::string BoundText(const stats::CramerRaoBound& b) {
  return IntervalText(b.bounded, "unbounded", b.std_dev, b.ci_low, b.ci_high, b.ci_high_unbounded);
}

std::string RatioText(const stats::BoundRatio& g) {
  return IntervalText(g.defined, "n/a (unbounded)", g.ratio, g.ci_low, g.ci_high,
                      g.ci_high_unbounded);
}

std::string DepthText(double depth) {
  char text[32];
  std::snprintf(text, sizeof text, "%.4g", depth);
  return text;
}

}  // namespace

std::string FormatEstimationTable(const EstimationResult& r) {
  std::string out;
  char line[512];
  const size_t mid = r.reference_depths.size() / 2;
  std::string nuisance;
  for (size_t k = 1; k < r.parameters.size(); ++k) {
    if (k > 1) nuisance += ", ";
    nuisance += r.parameters[k];
  }
  std::snprintf(line, sizeof line,
                "\nestimation of depth (voxels), bound at depth %s; nuisance: %s\n%-8s %5s  "
                "%-26s %-26s %-22s %-22s\n",
                DepthText(r.reference_depths[mid]).c_str(),
                nuisance.empty() ? "none" : nuisance.c_str(), "input", "dim", "bound, depth alone",
                "bound, others unknown", "RMSE linear", "RMSE ML");
  out += line;
  for (const ViewEstimation& v : r.views) {
    char wiener[48], ml[48];
    std::snprintf(wiener, sizeof wiener, "%.3f (bias %+.3f)", v.wiener.rmse, v.wiener.bias);
    std::snprintf(ml, sizeof ml, "%.3f (bias %+.3f)", v.ml.rmse, v.ml.bias);
    std::snprintf(line, sizeof line, "%-8s %5lld  %-26s %-26s %-22s %-22s\n", v.view.c_str(),
                  static_cast<long long>(v.dimension), BoundText(v.depth_alone[mid]).c_str(),
                  BoundText(v.depth_marginal[mid]).c_str(), wiener, ml);
    out += line;
  }
  // Depth by depth: the gain of stereo is not one number.
  std::snprintf(line, sizeof line,
                "by reference depth: bound with the others unknown, the ML estimator's bias and "
                "efficiency (bound^2 / MSE, test images nearest the depth),\nand stereo's bound "
                "over the eye's (%.3g %% joint interval; below 1: stereo tells depth better)\n"
                "%-6s %-8s %-26s %-18s %-10s %s\n",
                100 * r.confidence, "depth", "input", "bound, others unknown", "ML bias",
                "efficiency", "stereo / eye");
  out += line;
  for (size_t j = 0; j < r.reference_depths.size(); ++j)
    for (const ViewEstimation& v : r.views) {
      std::string gain;
      for (const StereoGain& g : r.stereo_gain)
        if (g.eye == v.view) gain = RatioText(g.by_depth[j]);
      const stats::EstimationError& e = v.ml_by_depth[j];
      char bias[48] = "-", efficiency[24] = "-";
      if (e.n >= 2) {
        std::snprintf(bias, sizeof bias, "%+.3f +- %.3f", e.bias, e.bias_se);
        if (const double eff = Efficiency(v, j); eff > 0)
          std::snprintf(efficiency, sizeof efficiency, "%.3f", eff);
      }
      std::snprintf(line, sizeof line, "%-6s %-8s %-26s %-18s %-10s %s\n",
                    DepthText(r.reference_depths[j]).c_str(), v.view.c_str(),
                    BoundText(v.depth_marginal[j]).c_str(), bias, efficiency, gain.c_str());
      out += line;
    }
  for (const EstimationComparison& c : CompareWithinPoint(r, r.confidence)) {
    std::snprintf(line, sizeof line,
                  "  %s vs %s, %s estimator: MSE difference %+.4f [%+.4f, %+.4f] voxels^2 "
                  "(paired, p = %.3g)\n",
                  c.a.c_str(), c.b.c_str(), c.estimator.c_str(), c.difference.estimate,
                  c.difference.ci_low, c.difference.ci_high, c.difference.p_value);
    out += line;
  }
  return out;
}

namespace {

nlohmann::json BoundJson(const stats::CramerRaoBound& b) {
  // Unbounded is said, never written as a number.
  return {
      {"bounded", b.bounded},
      {"std_dev", b.bounded ? nlohmann::json(b.std_dev) : nlohmann::json(nullptr)},
      {"variance", b.bounded ? nlohmann::json(b.variance) : nlohmann::json(nullptr)},
      {"ci",
       {b.ci_high_unbounded && b.ci_low == 0 ? nlohmann::json(nullptr) : nlohmann::json(b.ci_low),
        b.ci_high_unbounded ? nlohmann::json(nullptr) : nlohmann::json(b.ci_high)}},
      {"confidence", b.confidence}};
}

nlohmann::json RatioJson(const stats::BoundRatio& g) {
  return {
      {"defined", g.defined},
      {"ratio", g.defined ? nlohmann::json(g.ratio) : nlohmann::json(nullptr)},
      {"ci",
       {g.defined ? nlohmann::json(g.ci_low) : nlohmann::json(nullptr),
        g.defined && !g.ci_high_unbounded ? nlohmann::json(g.ci_high) : nlohmann::json(nullptr)}},
      {"confidence", g.confidence},
      {"interval", "joint (Bonferroni), conservative"}};
}

// Stereo's bound over this eye's at reference depth j, when both are inputs.
const stats::BoundRatio* GainOf(const EstimationResult& r, const std::string& eye, size_t j) {
  for (const StereoGain& g : r.stereo_gain)
    if (g.eye == eye) return &g.by_depth[j];
  return nullptr;
}

nlohmann::json ErrorJson(const stats::EstimationError& e) {
  return {{"rmse", e.rmse},
          {"rmse_se", e.rmse_se},
          {"bias", e.bias},
          {"bias_se", e.bias_se},
          {"n", e.n}};
}

}  // namespace

namespace {

const ViewEstimation* FindView(const EstimationResult& r, const std::string& view) {
  for (const ViewEstimation& v : r.views)
    if (v.view == view) return &v;
  return nullptr;
}

}  // namespace

std::vector<EstimationComparison> CompareWithinPoint(const EstimationResult& r, double confidence) {
  std::vector<EstimationComparison> out;
  const ViewEstimation* stereo = FindView(r, "stereo");
  if (!stereo || r.truths.empty()) return out;
  const std::vector<double>& truth = r.truths[0];
  for (const char* eye : {"left", "right"})
    if (const ViewEstimation* v = FindView(r, eye)) {
      out.push_back({"stereo", eye, "linear",
                     stats::CompareMse(stereo->wiener_estimates, truth, v->wiener_estimates, truth,
                                       true, confidence)});
      out.push_back({"stereo", eye, "ml",
                     stats::CompareMse(stereo->ml_estimates, truth, v->ml_estimates, truth, true,
                                       confidence)});
    }
  return out;
}

namespace {

constexpr const char* kCsvColumns =
    "parameters,input,dimension,reference_depth,bound_alone,bound_alone_ci_low,"
    "bound_alone_ci_high,bound_others_unknown,bound_others_unknown_ci_low,"
    "bound_others_unknown_ci_high,rmse_linear,bias_linear,rmse_ml,bias_ml,efficiency_ml,stereo_"
    "ratio,"
    "stereo_ratio_ci_low,stereo_ratio_ci_high\n";

class EstimationKind final : public Task {
 public:
  std::string name() const override { return "estimation"; }
  TaskPlan Plan(const Config& c) const override {
    return EstimationPlan(ReadEstimationSettings(c));
  }
  void Check(const Config& c) const override { CheckEstimation(c); }
  std::unique_ptr<PointTask> Build(const Config& c, ImageData data) const override {
    return std::make_unique<EstimationPoint>(c, data);
  }
  std::unique_ptr<TaskComparisons> NewComparisons(const Config& c) const override {
    return std::make_unique<EstimationComparisons>(c);
  }
  std::string TableFile() const override { return "estimation.csv"; }
  std::string TableHeader(const Config& c) const override {
    std::string csv = "point,";
    for (const Sweep& sw : c.sweeps()) csv += sw.key + ",";
    return csv + kCsvColumns;
  }
  nlohmann::json TaskJson() const override { return "estimation"; }
};

}  // namespace

const Task& EstimationTask() {
  static const EstimationKind kind;
  return kind;
}

std::vector<std::string> EstimationRecord::TableRows(size_t index, const SweepPoint& point) const {
  const EstimationResult& r = result_;
  std::vector<std::string> rows;
  const std::string label = PointLabel(point);
  for (const ViewEstimation& v : r.views)
    for (size_t j = 0; j < r.reference_depths.size(); ++j) {
      const stats::BoundRatio* g = GainOf(r, v.view, j);
      std::string row = std::to_string(index);
      auto field = [&row](const std::string& text) {
        row += ',';
        row += text;
      };
      for (const auto& [key, value] : point) field(CsvNumber(value));
      field('"' + label + '"');
      field(v.view);
      field(std::to_string(v.dimension));
      field(CsvNumber(r.reference_depths[j]));
      for (const stats::CramerRaoBound* b : {&v.depth_alone[j], &v.depth_marginal[j]}) {
        field(b->bounded ? CsvNumber(b->std_dev) : std::string("unbounded"));
        field(CsvNumber(b->ci_low));
        field(b->ci_high_unbounded ? std::string("inf") : CsvNumber(b->ci_high));
      }
      field(CsvNumber(v.wiener_by_depth[j].rmse));
      field(CsvNumber(v.wiener_by_depth[j].bias));
      field(CsvNumber(v.ml_by_depth[j].rmse));
      field(CsvNumber(v.ml_by_depth[j].bias));
      field(CsvNumber(Efficiency(v, j)));
      if (g && g->defined) {
        field(CsvNumber(g->ratio));
        field(CsvNumber(g->ci_low));
        field(g->ci_high_unbounded ? std::string("inf") : CsvNumber(g->ci_high));
      } else {
        field("");
        field("");
        field("");
      }
      row += '\n';
      rows.push_back(std::move(row));
    }
  return rows;
}

nlohmann::json EstimationRecord::Write(const std::filesystem::path& dir, const std::string& name,
                                       size_t, const SweepPoint&, const Config&) const {
  namespace fs = std::filesystem;
  const EstimationResult& r = result_;
  auto npy = [&](const std::string& file, const std::vector<double>& v) {
    io::WriteNpy((fs::path(dir) / name / file).string(), v, {static_cast<int64_t>(v.size())});
    return std::string(name).append("/").append(file);
  };
  nlohmann::json truths = nlohmann::json::object();
  for (size_t k = 0; k < r.parameters.size(); ++k)
    truths[r.parameters[k]] =
        npy(std::string("truth_").append(r.parameters[k]).append(".npy"), r.truths[k]);
  nlohmann::json inputs = nlohmann::json::array();
  for (const ViewEstimation& v : r.views) {
    nlohmann::json bounds = nlohmann::json::array();
    for (size_t j = 0; j < r.reference_depths.size(); ++j) {
      nlohmann::json info = nlohmann::json::array();
      for (Eigen::Index a = 0; a < v.information[j].rows(); ++a) {
        nlohmann::json row = nlohmann::json::array();
        for (Eigen::Index b = 0; b < v.information[j].cols(); ++b)
          row.push_back(v.information[j](a, b));
        info.push_back(row);
      }
      nlohmann::json ml = ErrorJson(v.ml_by_depth[j]);
      ml["efficiency"] = Efficiency(v, j);
      const stats::BoundRatio* g = GainOf(r, v.view, j);
      const nlohmann::json gain = g ? RatioJson(*g) : nlohmann::json(nullptr);
      bounds.push_back({{"depth", r.reference_depths[j]},
                        {"alone", BoundJson(v.depth_alone[j])},
                        {"others_unknown", BoundJson(v.depth_marginal[j])},
                        {"information", info},
                        {"linear", ErrorJson(v.wiener_by_depth[j])},
                        {"ml", ml},
                        {"stereo_gain", gain}});
    }
    inputs.push_back(
        {{"input", v.view},
         {"dimension", v.dimension},
         {"bound", bounds},
         {"linear", ErrorJson(v.wiener)},
         {"ml", ErrorJson(v.ml)},
         {"ml_covariance_dof", v.ml_dof},
         {"estimates",
          {{"linear", npy(std::string("estimates_").append(v.view).append("_linear.npy"),
                          v.wiener_estimates)},
           {"ml",
            npy(std::string("estimates_").append(v.view).append("_ml.npy"), v.ml_estimates)}}}});
  }
  nlohmann::json gains = nlohmann::json::array();
  for (const StereoGain& g : r.stereo_gain) {
    nlohmann::json by_depth = nlohmann::json::array();
    for (size_t j = 0; j < g.by_depth.size(); ++j) {
      nlohmann::json one = RatioJson(g.by_depth[j]);
      one["depth"] = r.reference_depths[j];
      by_depth.push_back(one);
    }
    gains.push_back({{"eye", g.eye}, {"by_depth", by_depth}});
  }
  return {{"estimation",
           {{"parameters", r.parameters},
            {"reference_depths", r.reference_depths},
            {"truths", truths},
            {"inputs", inputs},
            {"stereo_gain", gains}}}};
}

std::string EstimationRecord::ConsoleTable(const SweepPoint& point) const {
  const std::string label = PointLabel(point);
  return (label.empty() ? "" : "\npoint: " + label) + FormatEstimationTable(result_);
}

void EstimationRecord::Check() const {
  for (const ViewEstimation& v : result_.views)
    for (const auto* estimates : {&v.wiener_estimates, &v.ml_estimates})
      for (double e : *estimates)
        if (!std::isfinite(e))
          throw Error("input '" + v.view + "': an estimate is not a finite number (" +
                      std::to_string(e) + "): the estimator degenerated; see docs/estimation.md");
}

EstimationComparisons::EstimationComparisons(const Config& config)
    : points_(config.SweepPoints()),
      reference_(StudyComparisons(config).reference()),
      confidence_(config.GetFloat("observer.confidence")) {}

size_t EstimationComparisons::AddPoint(size_t index, const SweepPoint&, const PointRecord& record) {
  const EstimationResult& r = dynamic_cast<const EstimationRecord&>(record).result();
  const size_t first = comparisons_.size();
  for (const EstimationComparison& c : CompareWithinPoint(r, confidence_))
    comparisons_.push_back({false, index, 0, c.a, c.b, c.estimator, "", c.difference});
  if (index == reference_) {
    reference_result_ = r;
    for (auto& [k, waiting] : waiting_) CompareWithReference(k, waiting);
    waiting_.clear();
  } else if (reference_result_) {
    CompareWithReference(index, r);
  } else {
    waiting_.emplace(index, r);
  }
  return first;
}

void EstimationComparisons::CompareWithReference(size_t index, const EstimationResult& r) {
  const EstimationResult& ref = *reference_result_;
  // Paired when the swept keys that differ keep the test images the same (as detection's
  // comparisons pair them: study/comparisons.h), and so their true parameters.
  std::string unpaired;
  const SweepPoint& a = points_[index];
  const SweepPoint& b = points_[reference_];
  for (size_t i = 0; i < a.size(); ++i)
    if (a[i].second != b[i].second && !KeepsImagesPaired(a[i].first)) unpaired = a[i].first;
  const bool paired = unpaired.empty() && ref.truths == r.truths;
  for (const ViewEstimation& v : r.views)
    if (const ViewEstimation* w = FindView(ref, v.view))
      for (const char* estimator : {"linear", "ml"}) {
        const bool linear = std::string(estimator) == "linear";
        comparisons_.push_back(
            {true, index, reference_, v.view, v.view, estimator, unpaired,
             stats::CompareMse(linear ? v.wiener_estimates : v.ml_estimates, r.truths[0],
                               linear ? w->wiener_estimates : w->ml_estimates, ref.truths[0],
                               paired, confidence_)});
      }
}

nlohmann::json EstimationComparisons::ToJson() const {
  std::vector<double> p;
  for (const Entry& e : comparisons_) p.push_back(e.difference.p_value);
  const std::vector<double> holm = stats::HolmAdjusted(p);
  nlohmann::json within = nlohmann::json::array(), between = nlohmann::json::array();
  for (size_t i = 0; i < comparisons_.size(); ++i) {
    const Entry& c = comparisons_[i];
    const stats::Difference& d = c.difference;
    nlohmann::json j = {{"mse_difference", d.estimate},
                        {"standard_error", d.standard_error},
                        {"ci", {d.ci_low, d.ci_high}},
                        {"p_value", d.p_value},
                        {"p_holm", holm[i]},
                        {"paired", d.paired},
                        {"confidence", d.confidence},
                        {"point", c.point},
                        {"estimator", c.estimator}};
    if (c.between_points) {
      j["reference_point"] = c.other_point;
      j["input"] = c.a;
      if (!c.unpaired_because.empty()) j["unpaired_because"] = c.unpaired_because;
      between.push_back(j);
    } else {
      j["a"] = c.a;
      j["b"] = c.b;
      within.push_back(j);
    }
  }
  return {{"within_points", within},
          {"between_points", between},
          {"hypotheses", comparisons_.size()},
          {"adjustment", "holm"}};
}

}  // namespace stereobs::study
