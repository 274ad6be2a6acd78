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
#include "stereobs/study/pipeline.h"
#include "stereobs/study/results.h"
#include "stereobs/study/study_config.h"

namespace stereobs::study {
namespace {

constexpr int64_t kBatch = 32;  // images rendered at once, then accumulated in index order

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
           "(Fisher information, Cramer-Rao bounds, estimators: docs/estimation.md)")
      .OneOf({"detection", "estimation"});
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

void CheckEstimation(const Config& config) {
  const EstimationSettings s = ReadEstimationSettings(config);
  const StudyPipeline pipeline(config.AtPoint(AtValues(s, Centre(s))));
  CheckVolumeView(config, s, pipeline);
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

EstimationResult RunEstimation(const Config& config, ProgressReporter* progress,
                               const std::atomic<bool>* stop) {
  const EstimationSettings s = ReadEstimationSettings(config);
  const size_t m = s.parameters.size();
  const std::vector<double> centre = Centre(s);
  // The observers read where the signal is at the centre of its ranges.
  const StudyPipeline pipeline(config.AtPoint(AtValues(s, centre)));
  CheckVolumeView(config, s, pipeline);
  const Extent3 extent = pipeline.model().extent();
  const uint64_t seed = static_cast<uint64_t>(config.GetInt("study.seed"));
  auto model_at = [&](const std::vector<double>& theta) {
    return pipeline.model().WithSignal(
        object::CreateSignal(config.AtPoint(AtValues(s, theta)), extent));
  };
  const size_t views = s.views.size();
  EstimationResult result;
  for (const EstimationParameter& p : s.parameters) result.parameters.push_back(p.name);
  result.views.resize(views);
  result.confidence = s.confidence;
  for (size_t v = 0; v < views; ++v) result.views[v].view = s.views[v];

  // Renders images [begin, end) of the models models(i), in parallel, and hands each image's
  // views to `add` in index order. False when stopped.
  auto render = [&](int64_t begin, int64_t end,
                    const std::function<std::vector<object::ObjectModel>(int64_t)>& models,
                    const std::function<void(
                        int64_t, const std::vector<std::vector<Eigen::VectorXd>>&)>& add) {
    for (int64_t b0 = begin; b0 < end; b0 += kBatch) {
      if (stop && stop->load()) return false;
      const int64_t b1 = std::min(end, b0 + kBatch);
      // [image][setting][view]
      std::vector<std::vector<std::vector<Eigen::VectorXd>>> batch(static_cast<size_t>(b1 - b0));
      ParallelFor(b0, b1, [&](int64_t i) {
        const std::vector<object::ObjectModel> ms = models(i);
        auto& out = batch[static_cast<size_t>(i - b0)];
        for (const object::ObjectModel& model : ms) {
          const observer::ObserverInputs in =
              pipeline.InputsOf(model, {object::Hypothesis::kPresent, static_cast<uint32_t>(i)});
          std::vector<Eigen::VectorXd> per_view;
          for (const std::string& view : s.views) per_view.push_back(ViewOf(in, view));
          out.push_back(std::move(per_view));
        }
        if (progress) progress->Add(static_cast<int64_t>(ms.size()));
      });
      for (int64_t i = b0; i < b1; ++i) add(i, batch[static_cast<size_t>(i - b0)]);
      result.images += (b1 - b0) * static_cast<int64_t>(batch.empty() ? 0 : batch[0].size());
    }
    return true;
  };

  // 1. The bound at each reference depth, and what the maximum-likelihood estimator's mean
  // model needs there: the mean, its derivatives and the nuisances' second derivatives. Every
  // reference depth uses the same backgrounds (images 0..N-1): each bound has its own N
  // independent images, and the means' common background noise cancels in their differences.
  const double h = s.step;
  std::vector<Eigen::MatrixXd> reference_scatter(views);  // summed over the depths
  std::vector<std::vector<stats::SmoothMeanModel::Reference>> references(views);
  std::vector<std::vector<stats::FisherInformation>> fisher(views);
  for (int64_t j = 0; j < s.points; ++j) {
    std::vector<double> theta = centre;
    theta[0] = s.parameters[0].lo + (s.parameters[0].hi - s.parameters[0].lo) *
                                        static_cast<double>(j) / static_cast<double>(s.points - 1);
    result.reference_depths.push_back(theta[0]);
    std::vector<object::ObjectModel> models = {model_at(theta)};
    for (size_t k = 0; k < m; ++k)
      for (double sign : {1.0, -1.0}) {
        std::vector<double> t = theta;
        t[k] += sign * h;
        models.push_back(model_at(t));
      }
    // The mean model needs each nuisance across its range: the images at its ends too, unless
    // they are the +- h ones already.
    const std::vector<size_t> ends = EndModels(s);
    for (size_t k = 1; k < m; ++k)
      if (ends[k] != 1 + 2 * k)
        for (double sign : {1.0, -1.0}) {
          std::vector<double> t = theta;
          t[k] += sign * s.parameters[k].half_width();
          models.push_back(model_at(t));
        }
    STEREOBS_CHECK_EQ(models.size(), ModelsPerReferenceImage(s));
    std::vector<stats::ClassMoments> images, derivatives;
    // [view][k]: the sums of the images at nuisance k's range ends, (+ end) - (- end) and
    // (+ end) + (- end).
    std::vector<std::vector<std::array<Eigen::VectorXd, 2>>> sides(
        views, std::vector<std::array<Eigen::VectorXd, 2>>(m));
    for (size_t v = 0; v < views; ++v) {
      images.emplace_back(0);
      derivatives.emplace_back(0);
    }
    const bool done = render(
        0, s.images_per_point, [&](int64_t) { return models; },
        [&](int64_t, const std::vector<std::vector<Eigen::VectorXd>>& x) {
          for (size_t v = 0; v < views; ++v) {
            const Eigen::Index p = x[0][v].size();
            if (images[v].dimension() == 0) {
              images[v] = stats::ClassMoments(p);
              derivatives[v] = stats::ClassMoments(p * static_cast<Eigen::Index>(m));
              for (auto& side : sides[v])
                side = {Eigen::VectorXd::Zero(p), Eigen::VectorXd::Zero(p)};
            }
            images[v].Add(x[0][v]);
            Eigen::VectorXd d(p * static_cast<Eigen::Index>(m));
            for (size_t k = 0; k < m; ++k) {
              d.segment(static_cast<Eigen::Index>(k) * p, p) =
                  (x[1 + 2 * k][v] - x[2 + 2 * k][v]) / (2 * h);
              if (k > 0) {
                sides[v][k][0] += x[ends[k]][v] - x[ends[k] + 1][v];
                sides[v][k][1] += x[ends[k]][v] + x[ends[k] + 1][v];
              }
            }
            derivatives[v].Add(d);
          }
        });
    if (!done) {
      result.complete = false;
      return result;
    }
    const auto n = static_cast<double>(s.images_per_point);
    for (size_t v = 0; v < views; ++v) {
      const Eigen::Index p = images[v].dimension();
      const Eigen::MatrixXd d_mean = Eigen::Map<const Eigen::MatrixXd>(
          derivatives[v].mean().data(), p, static_cast<Eigen::Index>(m));
      std::vector<std::vector<Eigen::MatrixXd>> scatter(m, std::vector<Eigen::MatrixXd>(m));
      for (size_t a = 0; a < m; ++a)
        for (size_t b = 0; b < m; ++b)
          scatter[a][b] = derivatives[v].scatter().block(static_cast<Eigen::Index>(a) * p,
                                                         static_cast<Eigen::Index>(b) * p, p, p);
      ViewEstimation& out = result.views[v];
      out.dimension = p;
      try {
        const stats::FisherInformation f =
            stats::FisherFromImages(d_mean, scatter, s.images_per_point, images[v].Covariance(),
                                    s.images_per_point - 1, s.confidence);
        out.depth_alone.push_back(f.Alone(0));
        out.depth_marginal.push_back(f.Marginal(0));
        out.information.push_back(f.corrected());
        fisher[v].push_back(f);
      } catch (const Error& e) {
        throw Error("estimation, input '" + s.views[v] + "' at depth " +
                    FormatConfigValue(theta[0]) + ": " + e.what() +
                    "; raise estimation.images_per_point or shrink observer.roi_size");
      }
      if (reference_scatter[v].size() == 0) reference_scatter[v] = Eigen::MatrixXd::Zero(p, p);
      reference_scatter[v] += images[v].scatter();
      stats::SmoothMeanModel::Reference ref;
      ref.mean = images[v].mean();
      ref.slope = d_mean;
      // The cubic through the means at the range ends u = +- w with the slope D at the centre:
      // C = (mu(w) + mu(-w) - 2 mu) / w^2, E = 3 (mu(w) - mu(-w) - 2 w D) / w^3.
      ref.curvature = Eigen::MatrixXd::Zero(p, static_cast<Eigen::Index>(m));
      ref.third = Eigen::MatrixXd::Zero(p, static_cast<Eigen::Index>(m));
      for (size_t k = 1; k < m; ++k) {
        const auto col = static_cast<Eigen::Index>(k);
        const double w = s.parameters[k].half_width();
        ref.curvature.col(col) = (sides[v][k][1] / n - 2 * ref.mean) / (w * w);
        ref.third.col(col) = 3 * (sides[v][k][0] / n - 2 * w * d_mean.col(col)) / (w * w * w);
      }
      references[v].push_back(std::move(ref));
    }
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
  std::vector<stats::SmoothMeanModel> mean_models;
  for (size_t v = 0; v < views; ++v)
    mean_models.emplace_back(result.reference_depths, references[v], centre);

  // 2. The linear estimator, trained on images with random parameters; the same images'
  // residuals from the mean model give the maximum-likelihood estimator its covariance, from
  // backgrounds independent of each other and of the reference images.
  auto draw = [&](int64_t index) {
    const RandomStream stream{seed, Stream::kEstimationDraws, 0, static_cast<uint32_t>(index)};
    std::vector<double> theta(m);
    for (size_t k = 0; k < m; ++k)
      theta[k] =
          s.parameters[k].lo + (s.parameters[k].hi - s.parameters[k].lo) * stream.UniformAt(k);
    return theta;
  };
  const int64_t first_train = s.images_per_point, first_test = first_train + s.train;
  std::vector<stats::ClassMoments> joint, residuals;
  const bool trained = render(
      first_train, first_test,
      [&](int64_t i) { return std::vector<object::ObjectModel>{model_at(draw(i))}; },
      [&](int64_t i, const std::vector<std::vector<Eigen::VectorXd>>& x) {
        const std::vector<double> theta = draw(i);
        const Eigen::VectorXd t = Eigen::Map<const Eigen::VectorXd>(
            theta.data(), static_cast<Eigen::Index>(theta.size()));
        for (size_t v = 0; v < views; ++v) {
          const Eigen::Index p = x[0][v].size();
          if (joint.size() <= v) {
            joint.emplace_back(static_cast<Eigen::Index>(m) + p);
            residuals.emplace_back(p);
          }
          Eigen::VectorXd z(static_cast<Eigen::Index>(m) + p);
          for (size_t k = 0; k < m; ++k) z[static_cast<Eigen::Index>(k)] = theta[k];
          z.tail(p) = x[0][v];
          joint[v].Add(z);
          residuals[v].Add(x[0][v] - mean_models[v].Mean(t));
        }
      });
  if (!trained) {
    result.complete = false;
    return result;
  }
  std::vector<stats::LinearEstimator> wiener;
  std::vector<stats::MaximumLikelihoodEstimator> ml;
  std::vector<std::pair<double, double>> ranges;
  for (const EstimationParameter& p : s.parameters) ranges.emplace_back(p.lo, p.hi);
  for (size_t v = 0; v < views; ++v) {
    try {
      wiener.push_back(
          stats::TrainLinearEstimator(joint[v].mean(), joint[v].Covariance(), static_cast<int>(m)));
      // The reference depths' scatters, averaged: they share their backgrounds, so together
      // they count as the N - 1 degrees of freedom of one depth.
      const int64_t dof = (s.train - 1) + (s.images_per_point - 1);
      result.views[v].ml_dof = dof;
      ml.emplace_back(
          mean_models[v], ranges,
          (residuals[v].scatter() + reference_scatter[v] / static_cast<double>(s.points)) /
              static_cast<double>(dof));
    } catch (const Error& e) {
      throw Error("estimation, input '" + s.views[v] + "': " + e.what() +
                  "; raise estimation.train_images or shrink observer.roi_size");
    }
  }

  // 3. Both estimators on held-out images.
  result.truths.assign(m, {});
  const bool tested = render(
      first_test, first_test + s.test,
      [&](int64_t i) { return std::vector<object::ObjectModel>{model_at(draw(i))}; },
      [&](int64_t i, const std::vector<std::vector<Eigen::VectorXd>>& x) {
        const std::vector<double> theta = draw(i);
        for (size_t k = 0; k < m; ++k) result.truths[k].push_back(theta[k]);
        for (size_t v = 0; v < views; ++v) {
          result.views[v].wiener_estimates.push_back(wiener[v](x[0][v])[0]);
          result.views[v].ml_estimates.push_back(ml[v](x[0][v])[0]);
        }
      });
  if (!tested) {
    result.complete = false;
    return result;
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

nlohmann::json DifferenceJson(const stats::MseDifference& d) {
  return {{"mse_difference", d.estimate}, {"standard_error", d.standard_error},
          {"ci", {d.ci_low, d.ci_high}},  {"p_value", d.p_value},
          {"paired", d.paired},           {"confidence", d.confidence}};
}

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

bool RunEstimationStudy(const Config& config, const std::string& dir, int threads,
                        ProgressReporter* progress, const std::atomic<bool>* stop,
                        const std::function<void(size_t, const EstimationResult&)>& on_point) {
  namespace fs = std::filesystem;
  const auto start = std::chrono::steady_clock::now();
  const std::vector<SweepPoint> points = config.SweepPoints();
  nlohmann::json done = nlohmann::json::array();
  std::string csv = "point,";
  for (const Sweep& sw : config.sweeps()) csv += sw.key + ",";
  csv +=
      "parameters,input,dimension,reference_depth,bound_alone,bound_alone_ci_low,"
      "bound_alone_ci_high,bound_others_unknown,bound_others_unknown_ci_low,"
      "bound_others_unknown_ci_high,rmse_linear,bias_linear,rmse_ml,bias_ml,efficiency_ml,stereo_"
      "ratio,"
      "stereo_ratio_ci_low,stereo_ratio_ci_high\n";
  int64_t images = 0;
  std::vector<EstimationResult> finished;
  nlohmann::json within = nlohmann::json::array(), between = nlohmann::json::array();
  const double confidence = config.GetFloat("observer.confidence");
  auto save = [&](bool complete, const std::string& stopped) {
    nlohmann::json sweeps = nlohmann::json::array();
    for (const Sweep& sw : config.sweeps())
      sweeps.push_back({{"key", sw.key}, {"values", sw.values}});
    nlohmann::json doc;
    doc["software"] = {{"name", "stereobs"}, {"version", STEREOBS_VERSION}};
    doc["task"] = "estimation";
    doc["complete"] = complete;
    if (!stopped.empty()) doc["stopped"] = stopped;
    doc["points_total"] = points.size();
    doc["images"] = images;
    doc["seconds"] =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    doc["threads"] = threads;
    doc["saved_at"] = UtcNow();
    doc["sweep"] = sweeps;
    doc["points"] = done;
    doc["failed_points"] = nlohmann::json::array();
    doc["comparisons"] = {{"within_points", within}, {"between_points", between}};
    doc["config"] = io::ConfigToJson(config);
    doc["config_toml"] = config.ToToml();
    io::WriteTextFile((fs::path(dir) / "estimation.csv").string(), csv);
    io::WriteJson((fs::path(dir) / "results.json").string(), doc);
  };
  save(false, "");
  for (size_t index = 0; index < points.size(); ++index) {
    const SweepPoint& point = points[index];
    const EstimationResult r = RunEstimation(config.AtPoint(point), progress, stop);
    images += r.images;
    if (!r.complete) {
      save(false, "stopped");
      return false;
    }
    const std::string name = PointDirectory(index);
    std::error_code ec;
    fs::create_directories(fs::path(dir) / name, ec);
    if (ec) throw Error("cannot create '" + (fs::path(dir) / name).string() + "': " + ec.message());
    auto npy = [&](const std::string& file, const std::vector<double>& v) {
      io::WriteNpy((fs::path(dir) / name / file).string(), v, {static_cast<int64_t>(v.size())});
      return std::string(name).append("/").append(file);
    };
    nlohmann::json truths = nlohmann::json::object();
    for (size_t k = 0; k < r.parameters.size(); ++k)
      truths[r.parameters[k]] =
          npy(std::string("truth_").append(r.parameters[k]).append(".npy"), r.truths[k]);
    nlohmann::json inputs = nlohmann::json::array();
    const std::string label = PointLabel(point);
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
        csv += row;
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
    done.push_back({{"index", index},
                    {"parameters", Parameters(point)},
                    {"label", label},
                    {"directory", name},
                    {"images", r.images},
                    {"estimation",
                     {{"parameters", r.parameters},
                      {"reference_depths", r.reference_depths},
                      {"truths", truths},
                      {"inputs", inputs}}}});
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
    done.back()["estimation"]["stereo_gain"] = gains;
    for (const EstimationComparison& c : CompareWithinPoint(r, confidence)) {
      nlohmann::json j = DifferenceJson(c.difference);
      j["point"] = index;
      j["a"] = c.a;
      j["b"] = c.b;
      j["estimator"] = c.estimator;
      within.push_back(j);
    }
    // Each point against the first, input by input: paired when both drew the same true
    // parameters for the same test images (a sweep that leaves the ranges alone).
    if (!finished.empty()) {
      const EstimationResult& ref = finished.front();
      const bool paired = ref.truths == r.truths;
      for (const ViewEstimation& v : r.views)
        if (const ViewEstimation* w = FindView(ref, v.view))
          for (const char* estimator : {"linear", "ml"}) {
            const bool linear = std::string(estimator) == "linear";
            nlohmann::json j = DifferenceJson(stats::CompareMse(
                linear ? v.wiener_estimates : v.ml_estimates, r.truths[0],
                linear ? w->wiener_estimates : w->ml_estimates, ref.truths[0], paired, confidence));
            j["point"] = index;
            j["reference_point"] = 0;
            j["input"] = v.view;
            j["estimator"] = estimator;
            between.push_back(j);
          }
    }
    finished.push_back(r);
    save(false, "");
    if (on_point) on_point(index, r);
  }
  save(true, "");
  return true;
}

}  // namespace stereobs::study
