#include "stereobs/study/pipeline.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "stereobs/core/parallel.h"
#include "stereobs/core/test_support.h"
#include "stereobs/display/luminance.h"
#include "stereobs/object/object_config.h"
#include "stereobs/render/render_config.h"
#include "stereobs/study/detection.h"
#include "stereobs/study/estimation.h"
#include "stereobs/study/study_config.h"
#include "stereobs/study/test_util.h"

namespace stereobs::study {
namespace {

using stereobs::testing::ErrorOf;

// A small scene: 32^3 volume, 48 x 48 eyes, small ROIs.
std::vector<std::string> Small(std::vector<std::string> extra = {}) {
  std::vector<std::string> s = {
      "volume.size=32",
      "signal.depth=6",
      "signal.size=3",
      "camera.width=48",
      "camera.height=48",
      "camera.fov_y=30",
      "camera.focal_distance=96",
      "camera.eye_separation=12",
      "observer.roi_size=5",
      "observer.volume_roi_size=3",
      "observer.list=[\"hotelling:stereo\", \"hotelling:left\", \"hotelling:right\"]"};
  s.insert(s.end(), extra.begin(), extra.end());
  return s;
}

StudyResult RunSmall(const std::vector<std::string>& sets) {
  return StudyPipeline(LoadConfig(std::nullopt, sets)).Run();
}

const ObserverResult& Find(const StudyResult& r, const std::string& name) {
  for (const ObserverResult& o : r.observers)
    if (o.spec.name == name) return o;
  throw std::runtime_error("no observer " + name);
}

TEST(Pipeline, stereo_observer_is_never_below_the_left_only_one_on_the_same_data) {
  // The stereo input contains the left one, so its plug-in D^2 cannot be smaller.
  const StudyResult r = RunSmall(Small({"study.images_per_class=200"}));
  EXPECT_GE(Find(r, "hotelling:stereo").snr.d2, Find(r, "hotelling:left").snr.d2);
  EXPECT_GE(Find(r, "hotelling:stereo").snr.d2, Find(r, "hotelling:right").snr.d2);
  for (const ObserverResult& o : r.observers) {
    EXPECT_LE(o.snr.ci_low, o.snr.snr_corrected + 1e-12) << o.spec.name;
    EXPECT_GE(o.snr.ci_high, o.snr.snr_corrected) << o.spec.name;
    EXPECT_LE(o.auc.ci_low, o.auc.auc);
    EXPECT_GE(o.auc.ci_high, o.auc.auc);
    EXPECT_EQ(o.train[0], 100);
    EXPECT_EQ(o.test[1], 100);
  }
}

TEST(Pipeline, no_observer_beats_the_hotelling_observer_on_its_input) {
  const StudyResult r = RunSmall(
      Small({"study.images_per_class=800", "observer.lg_width=3", "observer.channel_count=3",
             "observer.volume_lg_width=2", "observer.volume_channel_count=2",
             "observer.list=[\"hotelling:stereo\", \"hotelling:left\", \"hotelling:volume\", "
             "\"cho:stereo\", \"cho:left\", \"cho:volume\", \"npw:stereo\", \"npw:left\", "
             "\"npw:volume\", \"npwe:stereo\", \"npwe:left\", \"bcho:stereo\", "
             "\"mscho_a:volume\", \"mscho_b:volume\", \"mscho_c:volume\"]"}));
  ASSERT_EQ(r.observers.size(), 15u);
  for (const ObserverResult& o : r.observers) {
    const ObserverResult& ideal = Find(r, "hotelling:" + observer::ViewName(o.spec.view));
    // Beyond estimation error: the observer's estimate within the ideal one's interval or below.
    EXPECT_LE(o.snr.snr_corrected, ideal.snr.ci_high) << o.spec.name;
    // Each efficiency has the same SNR on both sides: corrected ideal SNRs where the observer
    // has one, held-out SNRs always.
    ASSERT_TRUE(o.efficiency_held_out.has_value()) << o.spec.name;
    EXPECT_NEAR(*o.efficiency_held_out, std::pow(o.held_out.estimate / ideal.held_out.estimate, 2),
                1e-12);
    EXPECT_EQ(o.efficiency_ideal.has_value(),
              o.snr_correction == observer::SnrCorrection::kHotelling)
        << o.spec.name;
    if (o.efficiency_ideal) {
      EXPECT_NEAR(*o.efficiency_ideal, std::pow(o.snr.snr_corrected / ideal.snr.snr_corrected, 2),
                  1e-12);
    }
    EXPECT_GT(o.snr.snr_corrected, 0.3 * ideal.snr.snr_corrected) << o.spec.name;
  }
  EXPECT_EQ(*Find(r, "hotelling:left").efficiency_ideal, 1.0);
}

TEST(Pipeline, binocular_cho_sees_disparity_and_is_the_stereo_cho_at_zero_disparity) {
  const std::vector<std::string> sets =
      Small({"study.images_per_class=800", "observer.lg_width=3", "observer.channel_count=3",
             "observer.list=[\"cho:stereo\", \"bcho:stereo\"]"});
  std::vector<std::string> zero = sets;
  zero.push_back("observer.disparities=[0.0]");
  const StudyResult at_zero = RunSmall(zero);
  // One disparity of zero: the same channels in each eye, the same statistics bit for bit.
  EXPECT_EQ(at_zero.observers[1].dimension, at_zero.observers[0].dimension);
  EXPECT_EQ(at_zero.observers[1].statistics, at_zero.observers[0].statistics);
  EXPECT_EQ(at_zero.observers[1].snr.d2, at_zero.observers[0].snr.d2);
  // Channel pairs at disparities: the background behind and before the signal has other
  // disparities than the signal, and the pairs can tell them apart. On the default scene (the
  // small one has almost no stereo gain even for the Hotelling observer).
  const StudyResult r =
      RunSmall({"study.images_per_class=1000", "observer.disparities=[-2.0, 0.0, 2.0]",
                "observer.list=[\"cho:stereo\", \"bcho:stereo\"]"});
  EXPECT_GT(r.observers[1].snr.ci_low, r.observers[0].snr.ci_high);
}

TEST(Pipeline, a_measured_luminance_table_sampling_the_gsdf_gives_the_gsdf_results) {
  // The GSDF between 0.5 and 350 cd/m^2 at every 8-bit gray level, as a photometer would list it.
  const display::LuminanceResponse gsdf = display::LuminanceResponse::Gsdf(0.5, 350);
  std::string gray, luminance;
  for (int k = 0; k <= 255; ++k) {
    char g[48], l[48];
    std::snprintf(g, sizeof g, "%s%.17g", k ? ", " : "", k / 255.0);
    std::snprintf(l, sizeof l, "%s%.17g", k ? ", " : "", gsdf(k / 255.0));
    gray += g;
    luminance += l;
  }
  std::filesystem::create_directories(STEREOBS_TEST_TMP);
  const std::string path = std::string(STEREOBS_TEST_TMP) + "/gsdf_profile.toml";
  std::ofstream(path) << "name = \"GSDF as a table\"\nsource = \"the GSDF sampled\"\n"
                      << "[luminance]\ngray = [" << gray << "]\nleft = [" << luminance << "]\n";
  const std::vector<std::string> common = {"study.images_per_class=300", "display.bits=8",
                                           "display.noise_stddev=0.1"};
  std::vector<std::string> table = Small(common), keys = Small(common);
  table.push_back("display.profile=\"" + path + "\"");
  keys.push_back("display.luminance=\"gsdf\"");
  const StudyResult a = RunSmall(table), b = RunSmall(keys);
  for (size_t o = 0; o < a.observers.size(); ++o) {
    EXPECT_NEAR(a.observers[o].snr.d2, b.observers[o].snr.d2, 1e-6 * b.observers[o].snr.d2);
    EXPECT_NEAR(a.observers[o].auc.auc, b.observers[o].auc.auc, 1e-6);
  }
  EXPECT_GT(b.observers[0].snr.d2, 0.1);
}

TEST(Pipeline, results_are_identical_on_one_and_two_threads) {
  const std::vector<std::string> sets = Small({"study.images_per_class=120"});
  StudyResult one, two;
  {
    ThreadLimit limit(1);
    one = RunSmall(sets);
  }
  {
    ThreadLimit limit(2);
    two = RunSmall(sets);
  }
  ASSERT_EQ(one.observers.size(), two.observers.size());
  for (size_t o = 0; o < one.observers.size(); ++o) {
    EXPECT_EQ(one.observers[o].snr.d2, two.observers[o].snr.d2);
    EXPECT_EQ(one.observers[o].statistics, two.observers[o].statistics);
  }
}

// The analytic SNR of the linear x-ray render: pixel values are A f, with A the images of unit
// impulses, so for white voxel noise of variance s^2 the pixels have covariance s^2 A A^T and
// the mean difference is A s (the rendered signal).
// The linear render operator A of an x-ray configuration: each unit impulse (over a zero
// background) rendered into the ROIs of `roi` (left, then right, row by row).
Eigen::MatrixXd RenderOperator(const Config& config, const std::array<observer::Roi, 2>& roi) {
  const object::ObjectModel model =
      object::CreateObjectModel(config, study::ReadRandomness(config));
  const render::RenderSetup setup = render::CreateRenderSetup(config, model.extent());
  const int64_t size = roi[0].size;
  // The window holding both ROIs.
  const int64_t x0 = std::min(roi[0].x0, roi[1].x0), y0 = std::min(roi[0].y0, roi[1].y0);
  const render::PixelWindow window{x0, y0, std::max(roi[0].x0, roi[1].x0) + size - x0,
                                   std::max(roi[0].y0, roi[1].y0) + size - y0};
  const Eigen::MatrixXd w = study::testing::WindowOperator(setup, window, model.extent());
  const int64_t per_eye = window.width * window.height;
  Eigen::MatrixXd a(2 * size * size, w.cols());
  for (int eye = 0; eye < 2; ++eye) {
    const observer::Roi& r = roi[static_cast<size_t>(eye)];
    for (int64_t y = 0; y < size; ++y)
      for (int64_t x = 0; x < size; ++x)
        a.row(eye * size * size + y * size + x) =
            w.row(eye * per_eye + (r.y0 - y0 + y) * window.width + (r.x0 - x0 + x));
  }
  return a;
}

// The voxels of `config`'s signal, x fastest.
Eigen::VectorXd SignalVoxels(const Config& config, const Extent3& e) {
  const std::shared_ptr<const object::Signal> signal = object::CreateSignal(config, e);
  Eigen::VectorXd s(e.Count());
  for (int64_t k = 0; k < e.nz; ++k)
    for (int64_t j = 0; j < e.ny; ++j)
      for (int64_t i = 0; i < e.nx; ++i) s[i + e.nx * (j + e.ny * k)] = signal->ValueAt(i, j, k);
  return s;
}

TEST(Pipeline, xray_snr_from_rendered_images_matches_the_render_operator) {
  std::vector<std::string> sets =
      Small({"render.mode=xray", "volume.voxel_type=float32", "signal.amplitude=8",
             "study.images_per_class=600", "observer.roi_size=3"});
  const Config config = LoadConfig(std::nullopt, sets);
  const StudyPipeline pipeline(config);
  const StudyResult r = pipeline.Run();
  const Eigen::MatrixXd a = RenderOperator(config, r.roi);
  const object::ObjectModel model =
      object::CreateObjectModel(config, study::ReadRandomness(config));
  const Extent3 e = model.extent();
  const Eigen::VectorXd ds = a * SignalVoxels(config, e);
  const Eigen::MatrixXd k = 32.0 * 32.0 * a * a.transpose();
  const double analytic = std::sqrt(ds.dot(k.ldlt().solve(ds)));
  const ObserverResult& stereo = Find(r, "hotelling:stereo");
  EXPECT_GE(analytic, stereo.snr.ci_low) << "estimated " << stereo.snr.snr_corrected;
  EXPECT_LE(analytic, stereo.snr.ci_high) << "estimated " << stereo.snr.snr_corrected;
  EXPECT_GT(analytic, 0.5);  // a signal the study can see
}

// The estimation task on the small scene in x-ray mode with float voxels: linear and Gaussian.
std::vector<std::string> EstimationScene(std::vector<std::string> extra = {}) {
  std::vector<std::string> s =
      Small({"study.task=estimation", "render.mode=xray", "volume.voxel_type=float32",
             "signal.type=gaussian", "signal.size=2", "signal.amplitude=1500",
             "observer.roi_size=3", "estimation.depth_range=[5.0, 9.0]",
             "estimation.offset_x_range=[0.0, 0.0]", "estimation.points=9", "estimation.step=0.5",
             "estimation.images_per_point=400", "estimation.train_images=400",
             "estimation.test_images=1000", "estimation.views=[\"stereo\", \"left\"]"});
  s.insert(s.end(), extra.begin(), extra.end());
  return s;
}

TEST(Estimation, xray_fisher_information_matches_the_render_operator) {
  // Linear chain, white noise of variance sigma^2: J = d^T (sigma^2 A A^T)^-1 d with
  // d = A ds/dtheta, exactly the rendered signal's derivative. Four seeds: each estimate within
  // 25 %, their mean at the middle depth within 8 % (the spread over seeds is about 5.5 %).
  const Config config = LoadConfig(std::nullopt, EstimationScene());
  const Config centre = config.AtPoint({{"signal.depth", 7.0}});
  const StudyPipeline pipeline(centre);
  const Eigen::MatrixXd a = RenderOperator(centre, pipeline.roi());
  const Extent3 e = pipeline.model().extent();
  const Eigen::MatrixXd k = 32.0 * 32.0 * a * a.transpose();
  std::array<double, 2> mean_ratio{};
  EstimationResult r;
  for (int seed = 1; seed <= 4; ++seed) {
    std::vector<std::string> sets = EstimationScene();
    sets.push_back("study.seed=" + std::to_string(seed));
    r = RunEstimation(LoadConfig(std::nullopt, sets));
    ASSERT_TRUE(r.complete);
    for (size_t j = 0; j < r.reference_depths.size(); ++j) {
      const double depth = r.reference_depths[j], h = 0.5;
      const Eigen::VectorXd d = a *
                                (SignalVoxels(config.AtPoint({{"signal.depth", depth + h}}), e) -
                                 SignalVoxels(config.AtPoint({{"signal.depth", depth - h}}), e)) /
                                (2 * h);
      for (size_t v = 0; v < r.views.size(); ++v) {
        const Eigen::Index p = r.views[v].view == "stereo" ? 18 : 9;
        const Eigen::VectorXd dv = d.head(p);
        const double bound = 1 / std::sqrt(dv.dot(k.topLeftCorner(p, p).ldlt().solve(dv)));
        const stats::CramerRaoBound& b = r.views[v].depth_alone[j];
        ASSERT_TRUE(b.bounded) << r.views[v].view;
        EXPECT_NEAR(b.std_dev / bound, 1.0, 0.25) << r.views[v].view << " at " << depth;
        EXPECT_LT(bound, 1.0) << r.views[v].view;  // a depth the images can tell
        if (j == 4) mean_ratio[v] += b.std_dev / bound / 4;
      }
    }
  }
  EXPECT_NEAR(mean_ratio[0], 1.0, 0.08);
  EXPECT_NEAR(mean_ratio[1], 1.0, 0.08);
  // Stereo sees the depth through disparity as well: a tighter bound than one eye's.
  EXPECT_LT(r.views[0].depth_alone[4].ci_high, r.views[1].depth_alone[4].ci_low);
}

TEST(Estimation, xray_bound_of_the_partial_volume_sphere_matches_the_render_operator) {
  // The signal the estimation task is run with on spheres: J = d^T (sigma^2 A A^T)^-1 d in the
  // linear chain, d the render of the partial-volume sphere's finite difference. Four seeds:
  // each estimate at nine depths within 25 % of it, their mean over seeds and depths within 8 %.
  const std::vector<std::string> sets =
      EstimationScene({"signal.type=sphere", "signal.sampling=partial_volume", "signal.size=2.5",
                       "signal.amplitude=1500", "estimation.step=0.25"});
  const Config config = LoadConfig(std::nullopt, sets);
  const Config centre = config.AtPoint({{"signal.depth", 7.0}});
  const StudyPipeline pipeline(centre);
  const Eigen::MatrixXd a = RenderOperator(centre, pipeline.roi());
  const Extent3 e = pipeline.model().extent();
  const Eigen::MatrixXd k = 32.0 * 32.0 * a * a.transpose();
  std::array<double, 2> mean_ratio{};
  int count = 0;
  for (int seed = 1; seed <= 4; ++seed) {
    std::vector<std::string> seeded = sets;
    seeded.push_back("study.seed=" + std::to_string(seed));
    const EstimationResult r = RunEstimation(LoadConfig(std::nullopt, seeded));
    ASSERT_TRUE(r.complete);
    for (size_t j = 0; j < r.reference_depths.size(); ++j, ++count) {
      const double depth = r.reference_depths[j], h = 0.25;
      const Eigen::VectorXd d = a *
                                (SignalVoxels(config.AtPoint({{"signal.depth", depth + h}}), e) -
                                 SignalVoxels(config.AtPoint({{"signal.depth", depth - h}}), e)) /
                                (2 * h);
      for (size_t v = 0; v < r.views.size(); ++v) {
        const Eigen::Index p = r.views[v].view == "stereo" ? 18 : 9;
        const Eigen::VectorXd dv = d.head(p);
        const double bound = 1 / std::sqrt(dv.dot(k.topLeftCorner(p, p).ldlt().solve(dv)));
        const stats::CramerRaoBound& b = r.views[v].depth_alone[j];
        ASSERT_TRUE(b.bounded) << r.views[v].view;
        EXPECT_NEAR(b.std_dev / bound, 1.0, 0.25) << r.views[v].view << " at " << depth;
        EXPECT_LT(bound, 1.0) << r.views[v].view;
        mean_ratio[v] += b.std_dev / bound;
      }
    }
  }
  std::printf(
      "partial-volume sphere, x-ray: estimated / closed-form bound %.3f (stereo), %.3f "
      "(left), mean of %d depths x seeds\n",
      mean_ratio[0] / count, mean_ratio[1] / count, count);
  EXPECT_NEAR(mean_ratio[0] / count, 1.0, 0.08);
  EXPECT_NEAR(mean_ratio[1] / count, 1.0, 0.08);
}

TEST(Estimation, xray_maximum_likelihood_reaches_the_bound_with_the_offset_unknown) {
  // The linear Gaussian chain with the lateral offset a nuisance: the maximum-likelihood
  // estimator, depth and offset jointly, reaches the closed-form bound [J^-1]_00 (J from the
  // render operator) within 20 % at interior depths, unbiased, on the pair and on each eye; and
  // stereo's bound ratio covers the closed form's. 7 x 7 ROIs, so that one eye tells depth
  // from offset well enough for its bound to lie far inside the range; 1000 reference images,
  // so that their common background noise, which every mean of the model carries, moves the
  // estimates by a few hundredths of their error; 2000 training images, so that the
  // covariance costs the 98-input pair about 3 % of its information.
  const std::vector<std::string> sets = EstimationScene(
      {"estimation.offset_x_range=[-0.5, 0.5]",
       "estimation.views=[\"stereo\", \"left\", \"right\"]", "observer.roi_size=7",
       "signal.amplitude=2500", "estimation.step=0.25", "estimation.images_per_point=1000",
       "estimation.train_images=2000", "estimation.test_images=1500"});
  const Config config = LoadConfig(std::nullopt, sets);
  const Config centre = config.AtPoint({{"signal.depth", 7.0}});
  const StudyPipeline pipeline(centre);
  const Eigen::MatrixXd a = RenderOperator(centre, pipeline.roi());
  const Extent3 e = pipeline.model().extent();
  const Eigen::MatrixXd k = 32.0 * 32.0 * a * a.transpose();
  const EstimationResult r = RunEstimation(config);
  ASSERT_TRUE(r.complete);
  ASSERT_EQ(r.parameters, (std::vector<std::string>{"depth", "offset_x"}));
  const double h = 0.5;
  auto derivative = [&](double depth, const char* key) {
    const Config at = config.AtPoint({{"signal.depth", depth}});
    const double base = std::string(key) == "signal.depth" ? depth : 0.0;
    return Eigen::VectorXd(a *
                           (SignalVoxels(at.AtPoint({{key, base + h}}), e) -
                            SignalVoxels(at.AtPoint({{key, base - h}}), e)) /
                           (2 * h));
  };
  const std::vector<double>& truth = r.truths[0];
  const Eigen::Index eye_size = pipeline.roi()[0].size * pipeline.roi()[0].size;
  for (size_t v = 0; v < r.views.size(); ++v) {
    const ViewEstimation& view = r.views[v];
    const Eigen::Index first = view.view == "right" ? eye_size : 0,
                       p = view.view == "stereo" ? 2 * eye_size : eye_size;
    // The mean bound variance over the interior reference depths (6 to 8 voxels).
    double bound2 = 0;
    int count = 0;
    for (size_t j = 0; j < r.reference_depths.size(); ++j) {
      if (r.reference_depths[j] < 6 || r.reference_depths[j] > 8) continue;
      Eigen::MatrixXd d(p, 2);
      d.col(0) = derivative(r.reference_depths[j], "signal.depth").segment(first, p);
      d.col(1) = derivative(r.reference_depths[j], "signal.offset_x").segment(first, p);
      const Eigen::MatrixXd j_exact = d.transpose() * k.block(first, first, p, p).ldlt().solve(d);
      bound2 += j_exact.inverse()(0, 0);
      ++count;
    }
    bound2 /= count;
    std::vector<double> estimates, truths;
    for (size_t i = 0; i < truth.size(); ++i)
      if (truth[i] >= 6 && truth[i] <= 8) {
        estimates.push_back(view.ml_estimates[i]);
        truths.push_back(truth[i]);
      }
    const stats::EstimationError err = stats::ErrorOf(estimates, truths);
    ASSERT_GT(err.n, 500);
    ASSERT_LT(std::sqrt(bound2), 0.5) << view.view;  // far from the range's ends
    EXPECT_LT(err.rmse * err.rmse, 1.2 * bound2) << view.view;
    EXPECT_GT(err.rmse, std::sqrt(bound2) - 3 * err.rmse_se) << view.view;
    EXPECT_LT(std::abs(err.bias), 3 * err.bias_se) << view.view;
  }
  // Stereo's bound over each eye's, depth by depth: the interval covers the closed form.
  ASSERT_EQ(r.stereo_gain.size(), 2u);
  for (const StereoGain& g : r.stereo_gain) {
    const Eigen::Index first = g.eye == "right" ? eye_size : 0;
    for (size_t j = 0; j < r.reference_depths.size(); ++j) {
      Eigen::MatrixXd d(2 * eye_size, 2);
      d.col(0) = derivative(r.reference_depths[j], "signal.depth");
      d.col(1) = derivative(r.reference_depths[j], "signal.offset_x");
      const Eigen::MatrixXd de = d.middleRows(first, eye_size);
      const double stereo = (d.transpose() * k.ldlt().solve(d)).inverse()(0, 0),
                   eye =
                       (de.transpose() * k.block(first, first, eye_size, eye_size).ldlt().solve(de))
                           .inverse()(0, 0);
      const stats::BoundRatio& b = g.by_depth[j];
      ASSERT_TRUE(b.defined);
      EXPECT_LE(b.ci_low, std::sqrt(stereo / eye)) << g.eye << " at " << j;
      EXPECT_GE(b.ci_high, std::sqrt(stereo / eye)) << g.eye << " at " << j;
    }
  }
}

TEST(Estimation, no_depth_cue_is_an_unbounded_bound) {
  // A signal of amplitude 0 does not change with depth: no information, no bound.
  const EstimationResult r =
      RunEstimation(LoadConfig(std::nullopt, EstimationScene({"signal.amplitude=0"})));
  for (const ViewEstimation& v : r.views)
    for (size_t j = 0; j < r.reference_depths.size(); ++j) {
      EXPECT_FALSE(v.depth_alone[j].bounded) << v.view;
      EXPECT_FALSE(v.depth_marginal[j].bounded) << v.view;
    }
  EXPECT_NE(FormatEstimationTable(r).find("unbounded"), std::string::npos);
}

TEST(Estimation, identical_eyes_give_two_independent_looks_and_no_more) {
  // No eye separation, a noiseless volume and independent display noise in each eye: the
  // stereo pair is two independent noisy copies of one image, J_stereo = 2 J_eye.
  const EstimationResult r = RunEstimation(
      LoadConfig(std::nullopt,
                 EstimationScene({"camera.eye_separation=0", "background.white.stddev=0",
                                  "display.noise_stddev=20", "estimation.images_per_point=800"})));
  for (size_t j = 0; j < r.reference_depths.size(); ++j) {
    const double stereo = r.views[0].information[j](0, 0), eye = r.views[1].information[j](0, 0);
    EXPECT_NEAR(stereo / (2 * eye), 1.0, 0.15) << "at depth " << r.reference_depths[j];
  }
}

TEST(Pipeline, crosstalk_leaves_stereo_snr_unchanged_on_the_zero_parallax_plane) {
  // Signal centred on the plane of zero parallax (depth = n/2): both ROIs sit at the same
  // pixels and crosstalk is an invertible map of the ROI pair.
  const std::vector<std::string> base =
      Small({"study.images_per_class=200", "signal.depth=16", "signal.amplitude=30",
             "render.termination=0", "transfer.alpha0=0.02"});
  const StudyResult clean = RunSmall(base);
  std::vector<std::string> mixed = base;
  mixed.push_back("display.crosstalk=0.2");
  const StudyResult ghost = RunSmall(mixed);
  ASSERT_EQ(clean.roi[0].x0, clean.roi[1].x0);
  const double d0 = Find(clean, "hotelling:stereo").snr.d2,
               d1 = Find(ghost, "hotelling:stereo").snr.d2;
  EXPECT_NEAR(d1, d0, 1e-6 * d0);
  // The left-only observer does see a change: it now receives right-image pixels.
  EXPECT_GT(std::fabs(Find(ghost, "hotelling:left").snr.d2 - Find(clean, "hotelling:left").snr.d2),
            1e-3 * Find(clean, "hotelling:left").snr.d2);
}

TEST(Pipeline, crosstalk_with_disparity_changes_the_roi_observer) {
  const std::vector<std::string> base =
      Small({"study.images_per_class=200", "signal.amplitude=30", "camera.eye_separation=30"});
  const StudyResult clean = RunSmall(base);
  ASSERT_NE(clean.roi[0].x0, clean.roi[1].x0);  // the signal has disparity
  std::vector<std::string> mixed = base;
  mixed.push_back("display.crosstalk=0.3");
  const StudyResult ghost = RunSmall(mixed);
  const double d0 = Find(clean, "hotelling:stereo").snr.d2,
               d1 = Find(ghost, "hotelling:stereo").snr.d2;
  EXPECT_GT(std::fabs(d1 - d0), 1e-3 * d0);
}

TEST(Pipeline, region_generation_gives_the_pixels_of_whole_volumes_and_whole_frames) {
  // The observers' inputs from generated regions equal those from whole volumes and from whole
  // rendered frames, bit for bit: white noise (the region path), lumpy (generated whole and
  // cropped), parallel + trim, a passive display (rows next to the ROIs).
  for (const std::vector<std::string>& extra :
       {std::vector<std::string>{},
        {"background.type=lumpy", "background.lumpy.width=2"},
        {"camera.method=parallel_trim", "camera.eye_separation=12.86156124",
         "display.crosstalk=0.2"},
        {"display.technology=passive", "display.passive_fill=repeat", "display.crosstalk=0.1"},
        {"signal.type=gaussian", "signal.offset_x=4", "observer.list=[\"hotelling:volume\"]"},
        // A region well inside a larger volume, with ROI rows narrower than a SIMD packet.
        {"volume.size=64", "signal.depth=8", "camera.width=96", "camera.height=96",
         "camera.focal_distance=192", "observer.roi_size=3"}}) {
    std::vector<std::string> region = Small(extra), whole = Small(extra), frames = Small(extra);
    whole.push_back("study.region_only=false");
    frames.push_back("study.full_frames=true");
    const StudyPipeline a(LoadConfig(std::nullopt, region)), b(LoadConfig(std::nullopt, whole)),
        c(LoadConfig(std::nullopt, frames));
    for (const object::ImageKey key : {object::ImageKey{object::Hypothesis::kPresent, 3},
                                       object::ImageKey{object::Hypothesis::kAbsent, 8}}) {
      const observer::ObserverInputs x = a.Inputs(key), y = b.Inputs(key), z = c.Inputs(key);
      EXPECT_EQ(x.left, y.left) << extra.size();
      EXPECT_EQ(x.right, y.right);
      EXPECT_EQ(x.volume, y.volume);
      EXPECT_EQ(x.left, z.left) << extra.size();
      EXPECT_EQ(x.right, z.right);
      EXPECT_EQ(x.volume, z.volume);
    }
  }
}

TEST(Pipeline, models_sharing_a_background_give_each_model_its_own_inputs_bit_for_bit) {
  // InputsOfSignals draws the background once and renders again only the pixels whose rays
  // may read a signal's voxels; every model's inputs must be InputsOf's, on the fast white
  // path, the double-precision chain (lumpy, imaging noise, blur, float voxels), both stereo
  // methods, a passive display, whole frames and the volume observer.
  for (const std::vector<std::string>& extra :
       {std::vector<std::string>{},
        {"background.type=lumpy", "background.lumpy.width=2", "imaging.noise_stddev=8"},
        {"imaging.blur_sigma=0.7"},
        {"volume.voxel_type=float32", "imaging.noise_stddev=4"},
        {"camera.method=parallel_trim", "camera.eye_separation=12.86156124",
         "display.crosstalk=0.2"},
        {"display.technology=passive", "display.passive_fill=repeat", "display.crosstalk=0.1"},
        {"study.full_frames=true"},
        {"render.sampling=nearest", "observer.list=[\"hotelling:volume\"]"}}) {
    std::vector<std::string> sets = Small(extra);
    sets.push_back("signal.sampling=partial_volume");
    sets.push_back("signal.amplitude=40");
    const Config config = LoadConfig(std::nullopt, sets);
    const StudyPipeline pipeline(config);
    // The signal at its depth, a quarter voxel either way, a voxel aside, deeper and fainter.
    std::vector<object::ObjectModel> models;
    for (const std::vector<std::string>& at : {std::vector<std::string>{},
                                               {"signal.depth=6.25"},
                                               {"signal.depth=5.75"},
                                               {"signal.offset_x=1"},
                                               {"signal.depth=9", "signal.offset_y=-1.5"},
                                               {"signal.amplitude=5"}}) {
      std::vector<std::string> moved = sets;
      moved.insert(moved.end(), at.begin(), at.end());
      models.push_back(pipeline.model().WithSignal(
          object::CreateSignal(LoadConfig(std::nullopt, moved), pipeline.model().extent())));
    }
    const StudyPipeline::SignalSet set = pipeline.PrepareSignals(models);
    // The changed pixels are a part of each eye's window, not all of it or none.
    for (const render::PixelWindow& w : set.changed) EXPECT_GT(w.width * w.height, 0);
    for (const object::ImageKey key : {object::ImageKey{object::Hypothesis::kPresent, 3},
                                       object::ImageKey{object::Hypothesis::kAbsent, 8}}) {
      const std::vector<observer::ObserverInputs> shared = pipeline.InputsOfSignals(set, key);
      ASSERT_EQ(shared.size(), models.size());
      for (size_t m = 0; m < models.size(); ++m) {
        const observer::ObserverInputs alone = pipeline.InputsOf(models[m], key);
        EXPECT_EQ(shared[m].left, alone.left) << extra.size() << " model " << m;
        EXPECT_EQ(shared[m].right, alone.right) << extra.size() << " model " << m;
        EXPECT_EQ(shared[m].volume, alone.volume) << extra.size() << " model " << m;
      }
      // The models do differ where the signal is, or the test would prove nothing.
      if (key.hypothesis == object::Hypothesis::kPresent) {
        EXPECT_FALSE(shared[0].left == shared[1].left && shared[0].volume == shared[1].volume);
      }
    }
  }
}

TEST(Pipeline, the_example_pair_from_its_bands_is_the_whole_frame_bit_for_bit) {
  // The example pair rendered band by band, each band from the voxels its rays read, then
  // displayed: the pixels and PNG scale of the whole volume's whole frame, on the white path,
  // the double-precision chain, both stereo methods, a passive display with noise, uneven
  // bands, a frame whose outer rows miss the volume, and a blur (one band, the whole volume).
  struct Case {
    std::vector<std::string> extra;
    int64_t bands;
  };
  for (const Case& c : std::vector<Case>{
           {{}, 8},
           {{"background.type=lumpy", "background.lumpy.width=2", "imaging.noise_stddev=8"}, 8},
           {{"volume.voxel_type=float32", "imaging.noise_stddev=4"}, 8},
           {{"camera.method=parallel_trim", "camera.eye_separation=12.86156124",
             "display.crosstalk=0.2"},
            8},
           {{"display.technology=passive", "display.passive_fill=repeat", "display.crosstalk=0.1",
             "display.noise_stddev=0.02", "display.luminance=gsdf"},
            8},
           {{"camera.height=45", "camera.fov_y=50"}, 8},
           {{"camera.height=5", "observer.roi_size=3"}, 5},
           {{"imaging.blur_sigma=0.7"}, 1}}) {
    const StudyPipeline pipeline(LoadConfig(std::nullopt, Small(c.extra)));
    ASSERT_EQ(pipeline.example_bands(), c.bands) << c.extra.size();
    const object::ImageKey key{object::Hypothesis::kPresent, 0};
    const ExamplePair whole = pipeline.ExampleOf(pipeline.model(), key);
    ExampleState state;
    int64_t missing = 0;  // bands no ray of which meets the volume
    for (int64_t b = 0; b < pipeline.example_bands(); ++b) {
      const render::PixelWindow w = pipeline.ExampleBandWindow(b);
      missing += pipeline.render()
                     .caster.Footprint(pipeline.render().rig, w, pipeline.model().extent())
                     .empty();
      state.Fold(pipeline, key, b, pipeline.ExampleBand(pipeline.model(), key, b));
    }
    EXPECT_EQ(state.pair.shown.left, whole.shown.left) << c.extra.size();
    EXPECT_EQ(state.pair.shown.right, whole.shown.right) << c.extra.size();
    EXPECT_EQ(state.pair.png_scale, whole.png_scale);
    EXPECT_EQ(state.pair.png_offset, whole.png_offset);
    EXPECT_EQ(state.pair.units, whole.units);
    // The wide field of view leaves rows above and below the volume.
    if (c.extra.size() == 2 && c.extra[1] == "camera.fov_y=50") {
      EXPECT_GT(missing, 0);
    }
  }
}

TEST(Pipeline, the_example_state_between_bands_reads_back_and_refuses_other_rows) {
  const StudyPipeline pipeline(LoadConfig(std::nullopt, Small({"display.crosstalk=0.1"})));
  const object::ImageKey key{object::Hypothesis::kPresent, 0};
  const int64_t bands = pipeline.example_bands();
  ASSERT_GT(bands, 3);
  ExampleState state;
  for (int64_t b = 0; b < 3; ++b)
    state.Fold(pipeline, key, b, pipeline.ExampleBand(pipeline.model(), key, b));
  ByteWriter w;
  state.Write(w, 3, bands);
  const std::string bytes = w.Take();
  ExampleState back;
  ByteReader r(bytes, "an example");
  back.Read(r, 3, pipeline);
  r.ExpectEnd();
  EXPECT_EQ(back.frame.left, state.frame.left);
  EXPECT_EQ(back.frame.right, state.frame.right);
  // Read at another count of bands, the bytes do not fit.
  ByteReader early(bytes, "an example");
  EXPECT_NE(ErrorOf([&] { ExampleState().Read(early, 0, pipeline); }).find("does not fit"),
            std::string::npos);
  // The next band but one, or a band of other rows, is refused.
  EXPECT_NE(ErrorOf([&] {
              ExampleState s = back;
              s.Fold(pipeline, key, 3, pipeline.ExampleBand(pipeline.model(), key, 4));
            }).find("band 3"),
            std::string::npos);
  for (int64_t b = 3; b < bands; ++b)
    back.Fold(pipeline, key, b, pipeline.ExampleBand(pipeline.model(), key, b));
  const ExamplePair whole = pipeline.ExampleOf(pipeline.model(), key);
  EXPECT_EQ(back.pair.shown.left, whole.shown.left);
  EXPECT_EQ(back.pair.shown.right, whole.shown.right);
}

TEST(Pipeline, bad_studies_are_errors_naming_the_field) {
  std::string m = ErrorOf(
      [] { StudyPipeline(LoadConfig(std::nullopt, Small({"study.images_per_class=20"}))); });
  EXPECT_NE(m.find("study.images_per_class"), std::string::npos) << m;
  EXPECT_NE(m.find("needs at least"), std::string::npos) << m;
  m = ErrorOf([] { StudyPipeline(LoadConfig(std::nullopt, Small({"signal.type=none"}))); });
  EXPECT_NE(m.find("observers need a signal"), std::string::npos) << m;
  m = ErrorOf([] { StudyPipeline(LoadConfig(std::nullopt, Small({"observer.roi_size=60"}))); });
  EXPECT_NE(m.find("does not fit"), std::string::npos) << m;
  // A noiseless background has zero variance everywhere: no Hotelling template.
  m = ErrorOf([] { RunSmall(Small({"study.images_per_class=200", "background.white.stddev=0"})); });
  EXPECT_NE(m.find("singular"), std::string::npos) << m;
}

}  // namespace
}  // namespace stereobs::study
