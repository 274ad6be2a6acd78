#include "stereobs/study/search.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>

#include "stereobs/io/xlsx.h"
#include "stereobs/object/object_config.h"
#include "stereobs/observer/roi.h"
#include "stereobs/observer/training.h"
#include "stereobs/render/render_config.h"
#include "stereobs/render/volume_sampler.h"
#include "stereobs/study/pipeline.h"
#include "stereobs/study/study_config.h"
#include "stereobs/study/test_util.h"

namespace stereobs::study {
namespace {

using object::Hypothesis;

// A small scene whose disparity changes by about a pixel per candidate depth.
std::vector<std::string> SmallSearch(std::vector<std::string> extra = {}) {
  std::vector<std::string> s = {"study.task=search",
                                "volume.size=32",
                                "camera.width=48",
                                "camera.height=48",
                                "camera.fov_y=30",
                                "camera.focal_distance=96",
                                "camera.eye_separation=12",
                                "signal.depth=12",
                                "signal.size=2",
                                "signal.amplitude=60",
                                "search.lateral_extent=3",
                                "search.depth_range=[-6.0, 6.0]",
                                "search.depth_step=3",
                                "observer.roi_size=6",
                                "observer.volume_roi_size=4",
                                "observer.list=[\"hotelling:stereo\", \"hotelling:left\", "
                                "\"hotelling:volume\", \"cho:stereo\"]",
                                "study.images_per_class=600"};
  s.insert(s.end(), extra.begin(), extra.end());
  return s;
}

Config Load(const std::vector<std::string>& sets) { return LoadConfig(std::nullopt, sets); }

const SearchObserverResult& FindObserver(const SearchResult& r, const std::string& name) {
  for (const SearchObserverResult& o : r.observers)
    if (o.spec.name == name) return o;
  throw Error("no observer " + name);
}

TEST(Search, OneCandidateIsTheDetectionTask) {
  // With the region a single point, every present image holds the signal where detection puts
  // it, the templates are detection's, and the normalization is an increasing map of each
  // statistic: the ROC area of the rating is the detection AUC, bit for bit, internal noise
  // included (the search's draw at location 0 is detection's draw).
  const std::vector<std::string> sets = SmallSearch(
      {"search.lateral_extent=0", "search.depth_range=[0.0, 0.0]", "observer.internal_noise=0.3"});
  const SearchResult search = RunSearch(Load(sets));
  ASSERT_EQ(search.candidates.size(), 1u);
  std::vector<std::string> detection_sets;
  for (const std::string& kv : sets)
    if (kv.rfind("search.", 0) != 0 && kv != "study.task=search") detection_sets.push_back(kv);
  Config detection_config = Load(detection_sets);
  const StudyResult detection = StudyPipeline(detection_config).Run();
  ASSERT_EQ(detection.observers.size(), search.observers.size());
  for (size_t o = 0; o < search.observers.size(); ++o) {
    const SearchObserverResult& s = search.observers[o];
    EXPECT_EQ(s.roc.auc, detection.observers[o].auc.auc) << s.spec.name;
    EXPECT_EQ(s.roc.variance, detection.observers[o].auc.variance) << s.spec.name;
    // One location: every mark is on the lesion, so the LROC is the ROC.
    EXPECT_EQ(s.lroc.auc, s.roc.auc) << s.spec.name;
    EXPECT_EQ(s.pcl_all, 1.0);
  }
}

TEST(Search, AmplitudeZeroLocalizesAtChance) {
  // No signal: the mark is independent of where the lesion would be, so the expected share of
  // correct localizations is sum_g P(mark = g) P(lesion within tolerance of g). P(mark = g)
  // comes from the absent images' marks (other images, the same observer); P(within) from the
  // test images' drawn lesion centres.
  const SearchResult r = RunSearch(Load(SmallSearch({"signal.amplitude=0"})));
  for (const SearchObserverResult& o : r.observers) {
    std::map<uint32_t, double> marked;
    for (uint32_t g : o.marks[0]) marked[g] += 1.0 / static_cast<double>(o.marks[0].size());
    double expected = 0;
    for (const auto& [g, p] : marked) {
      const std::array<double, 3>& c = r.candidates[g];
      double within = 0;
      for (const std::array<double, 3>& t : r.truths) {
        const bool lateral = std::hypot(c[0] - t[0], c[1] - t[1]) <= r.settings.lateral_tolerance;
        const bool depth = std::fabs(c[2] - t[2]) <= r.settings.depth_tolerance;
        within += lateral && (depth || !o.sees_depth);
      }
      expected += p * within / static_cast<double>(r.truths.size());
    }
    const auto n = static_cast<double>(r.truths.size());
    // The binomial spread of the observed share plus that of the estimated mark distribution.
    const double sd = std::sqrt(2 * expected * (1 - expected) / n);
    EXPECT_NEAR(o.pcl_all, expected, 3 * sd) << o.spec.name;
    EXPECT_LT(expected, 0.35) << o.spec.name;  // chance is low: the test can tell
    EXPECT_NEAR(o.roc.auc, 0.5, 3 * std::sqrt(o.roc.variance)) << o.spec.name;
  }
}

TEST(Search, StereoLocalizesDepthWhereOneEyeCannot) {
  const SearchResult r = RunSearch(Load(SmallSearch()));
  const SearchObserverResult& stereo = FindObserver(r, "hotelling:stereo");
  const SearchObserverResult& left = FindObserver(r, "hotelling:left");
  const SearchObserverResult& volume = FindObserver(r, "hotelling:volume");
  EXPECT_TRUE(stereo.sees_depth);
  EXPECT_FALSE(left.sees_depth);
  // The candidate depths 3 voxels apart with tolerance 1.5: chance is about 1/4 to 1/3.
  EXPECT_GT(stereo.depth_correct, left.depth_correct + 0.1);
  EXPECT_GT(volume.depth_correct, 0.8);
  // Scored on the same (lateral) task, the pair localizes better than one eye.
  EXPECT_GT(stereo.lroc_lateral.auc, left.lroc_lateral.auc);
  EXPECT_EQ(left.lroc.auc, left.lroc_lateral.auc);
  // Every figure lies in [0, 1] and the intervals hold their estimates.
  for (const SearchObserverResult& o : r.observers) {
    for (const stats::AucEstimate* a : {&o.lroc, &o.roc, &o.afroc, &o.lroc_lateral}) {
      EXPECT_LE(a->ci_low, a->auc);
      EXPECT_GE(a->ci_high, a->auc);
    }
    EXPECT_LE(o.lroc.auc, o.roc.auc + 1e-12);  // localized TPF never exceeds the TPF
    for (size_t k = 1; k < o.pcl.size(); ++k) EXPECT_GE(o.pcl[k], o.pcl[k - 1]);
  }
}

TEST(Search, ShiftedTemplatesCostLittleAgainstEachLocationsOwn) {
  // The search trains each depth's template at the nominal column and applies it at every
  // lateral candidate of that depth (shifted). The per-location truth: a template trained
  // with the signal at that candidate, its own covariance there. On the small scene at the
  // region's corner (3 voxels right and up), the shifted template's AUC on the same held-out
  // images is within 0.02 of the own template's (docs/search.md).
  std::vector<std::string> base;
  for (const std::string& kv : SmallSearch({"signal.amplitude=25"}))
    if (kv.rfind("search.", 0) != 0 && kv != "study.task=search") base.push_back(kv);
  std::vector<std::string> corner = base;
  corner.insert(corner.end(), {"signal.offset_x=3", "signal.offset_y=3"});
  const Config nominal_config = Load(base), corner_config = Load(corner);
  const StudyPipeline nominal(nominal_config), at_corner(corner_config);
  const observer::ObserverSet& obs = nominal.observers();
  const int64_t train = nominal.split().train;
  const observer::TrainedObservers shifted(
      obs, observer::AccumulateTraining(
               obs, train, [&](const object::ImageKey& k) { return nominal.Inputs(k); }));
  const observer::TrainedObservers own(
      obs, observer::AccumulateTraining(
               obs, train, [&](const object::ImageKey& k) { return at_corner.Inputs(k); }));
  for (size_t o = 0; o < obs.size(); ++o) {
    std::array<std::vector<double>, 2> a, b;
    for (int64_t t = 0; t < nominal.split().test; ++t)
      for (int h = 0; h < 2; ++h) {
        const object::ImageKey key{static_cast<Hypothesis>(h),
                                   static_cast<uint32_t>(nominal.split().first_test + t)};
        const observer::ObserverInputs in = at_corner.Inputs(key);
        a[h].push_back(shifted.Statistic(o, in, key));
        b[h].push_back(own.Statistic(o, in, key));
      }
    const double auc_shifted = stats::EstimateAuc(a[1], a[0]).auc;
    const double auc_own = stats::EstimateAuc(b[1], b[0]).auc;
    EXPECT_NEAR(auc_shifted, auc_own, 0.02) << obs.spec(o).name;
    std::printf("%s: AUC with the shifted template %.4f, with its own %.4f\n",
                obs.spec(o).name.c_str(), auc_shifted, auc_own);
  }
}

// The x-ray render of float voxels is linear, f -> A f: with white voxel noise of variance
// sigma^2 around the mean m, the pixels of every candidate's regions of interest are jointly
// Gaussian with mean A m (+ A s for a lesion s) and covariance sigma^2 A A^T. The exact
// scanning Hotelling observer: at candidate g, w_g = K_g^-1 A_g s_g (s_g the signal centred on
// g), normalized by its exact mean and standard deviation under no lesion. Simulated here on
// images drawn from that Gaussian, with lesions drawn by this test's own generator.
TEST(Search, XrayLrocAreaMatchesTheExactScanningObserver) {
  const std::vector<std::string> sets = SmallSearch(
      {"render.mode=xray", "volume.voxel_type=float32", "signal.type=gaussian", "signal.size=1.5",
       "signal.amplitude=70", "signal.depth=10", "observer.roi_size=4", "search.lateral_extent=1",
       "search.depth_range=[-3.0, 3.0]", "observer.list=[\"hotelling:stereo\", \"hotelling:left\"]",
       "study.images_per_class=3000"});
  const Config config = Load(sets);
  const SearchResult study = RunSearch(config);
  const SearchPoint point(config);
  const StudyPipeline& pipeline = point.pipeline();
  const Extent3 e = pipeline.model().extent();
  const render::RenderSetup& setup = pipeline.render();
  const int64_t roi = pipeline.observers().settings().roi_size;
  const size_t candidates = study.candidates.size();
  ASSERT_EQ(candidates, 27u);
  // Every candidate's regions of interest, from the documented placement: the square around
  // the projection of its centre in each eye.
  std::vector<std::array<observer::Roi, 2>> rois;
  int64_t x0 = 1 << 30, y0 = 1 << 30, x1 = 0, y1 = 0;
  for (const std::array<double, 3>& c : study.candidates) {
    const observer::EyeRegions eyes = observer::PlaceEyeRegions(roi, setup.rig, VoxelToWorld(c, e));
    rois.push_back(eyes.roi);
    for (const observer::Roi& r : eyes.roi) {
      x0 = std::min(x0, r.x0), y0 = std::min(y0, r.y0);
      x1 = std::max(x1, r.x0 + roi), y1 = std::max(y1, r.y0 + roi);
    }
  }
  const render::PixelWindow window{x0, y0, x1 - x0, y1 - y0};
  const int64_t per_eye = window.width * window.height;
  // A over the window's pixels of both eyes.
  const Eigen::MatrixXd a = study::testing::WindowOperator(setup, window, e);
  auto pixel = [&](int eye, const observer::Roi& r, int64_t k) {
    return eye * per_eye + (r.y0 - y0 + k / roi) * window.width + (r.x0 - x0 + k % roi);
  };
  auto signal_at = [&](const std::array<double, 3>& c) {
    Config moved = config;
    char v[3][64];
    std::snprintf(v[0], sizeof v[0], "signal.offset_x=%.17g",
                  c[0] - static_cast<double>(e.nx - 1) / 2);
    std::snprintf(v[1], sizeof v[1], "signal.offset_y=%.17g",
                  c[1] - static_cast<double>(e.ny - 1) / 2);
    std::snprintf(v[2], sizeof v[2], "signal.depth=%.17g", c[2] + 0.5);
    for (const char* kv : v) moved.Set(kv);
    const std::shared_ptr<const object::Signal> s = object::CreateSignal(moved, e);
    Eigen::VectorXd image = Eigen::VectorXd::Zero(2 * per_eye);
    const object::VoxelBox b = s->Support(e);
    for (int64_t k = b.lo[2]; k < b.hi[2]; ++k)
      for (int64_t j = b.lo[1]; j < b.hi[1]; ++j)
        for (int64_t i = b.lo[0]; i < b.hi[0]; ++i)
          image += s->ValueAt(i, j, k) * a.col(i + e.nx * (j + e.ny * k));
    return image;
  };
  // Check the placement against the study's signal: its centre maps back to the candidate.
  ASSERT_NEAR(object::CreateSignal(config, e)->Centre()[2], study.candidates[13][2], 1e-9);
  const double sigma = 32, mean = 128;
  const Eigen::MatrixXd joint = sigma * sigma * a * a.transpose();
  const Eigen::VectorXd background = a * Eigen::VectorXd::Constant(e.Count(), mean);
  Eigen::MatrixXd jittered = joint;
  jittered.diagonal().array() += 1e-9 * joint.diagonal().mean();
  const Eigen::MatrixXd l = jittered.llt().matrixL();
  for (const char* name : {"hotelling:stereo", "hotelling:left"}) {
    const bool stereo = std::string(name) == "hotelling:stereo";
    const int eyes = stereo ? 2 : 1;
    std::vector<std::vector<int64_t>> rows(candidates);
    std::vector<Eigen::VectorXd> w(candidates);
    std::vector<double> mu(candidates), sd(candidates);
    for (size_t g = 0; g < candidates; ++g) {
      for (int eye = 0; eye < eyes; ++eye)
        for (int64_t k = 0; k < roi * roi; ++k) rows[g].push_back(pixel(eye, rois[g][eye], k));
      const auto n = static_cast<Eigen::Index>(rows[g].size());
      Eigen::MatrixXd kg(n, n);
      Eigen::VectorXd ds(n), m(n);
      const Eigen::VectorXd s = signal_at(study.candidates[g]);
      for (Eigen::Index r = 0; r < n; ++r) {
        ds[r] = s[rows[g][r]];
        m[r] = background[rows[g][r]];
        for (Eigen::Index c = 0; c < n; ++c) kg(r, c) = joint(rows[g][r], rows[g][c]);
      }
      w[g] = kg.ldlt().solve(ds);
      mu[g] = w[g].dot(m);
      sd[g] = std::sqrt(w[g].dot(kg * w[g]));
    }
    std::mt19937_64 rng(20261217);
    std::normal_distribution<double> normal;
    std::uniform_real_distribution<double> uniform(-1.0, 1.0);
    const std::array<double, 3> nominal = study.candidates[13];
    const int n = 6000;
    std::vector<double> absent, present;
    std::vector<char> localized;
    for (int h = 0; h < 2; ++h)
      for (int t = 0; t < n; ++t) {
        Eigen::VectorXd z(l.cols());
        for (Eigen::Index k = 0; k < z.size(); ++k) z[k] = normal(rng);
        Eigen::VectorXd x = background + l * z;
        std::array<double, 3> lesion{};
        if (h) {
          lesion = {nominal[0] + uniform(rng), nominal[1] + uniform(rng),
                    nominal[2] + 3 * uniform(rng)};
          x += signal_at(lesion);
        }
        double best = -HUGE_VAL;
        size_t mark = 0;
        for (size_t g = 0; g < candidates; ++g) {
          double t_g = 0;
          for (size_t r = 0; r < rows[g].size(); ++r)
            t_g += w[g][static_cast<Eigen::Index>(r)] * x[rows[g][r]];
          const double zg = (t_g - mu[g]) / sd[g];
          if (g == 0 || zg > best) best = zg, mark = g;
        }
        if (!h) {
          absent.push_back(best);
          continue;
        }
        present.push_back(best);
        const std::array<double, 3>& c = study.candidates[mark];
        const bool lateral =
            std::hypot(c[0] - lesion[0], c[1] - lesion[1]) <= study.settings.lateral_tolerance;
        const bool depth = std::fabs(c[2] - lesion[2]) <= study.settings.depth_tolerance;
        localized.push_back(lateral && (depth || !stereo) ? 1 : 0);
      }
    const stats::AucEstimate exact =
        stats::LrocArea({absent, present, localized}, study.settings.confidence);
    const SearchObserverResult& got = FindObserver(study, name);
    const double se = std::sqrt(got.lroc.variance + exact.variance);
    std::printf("%s: LROC area %.4f (study, trained) against %.4f (exact templates)\n", name,
                got.lroc.auc, exact.auc);
    EXPECT_NEAR(got.lroc.auc, exact.auc, 3 * se) << name;
    EXPECT_GT(exact.auc, 0.2) << name;  // a lesion the search finds, and
    EXPECT_LT(exact.auc, 0.9) << name;  // not always
  }
}

TEST(Search, SettingsAreCheckedByKey) {
  auto error = [](std::vector<std::string> extra) {
    try {
      CheckConfig(Load(SmallSearch(std::move(extra))));
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error({"search.lateral_extent=40"}).find("search"), std::string::npos);
  EXPECT_NE(error({"search.lateral_tolerance=0.2"}).find("search.lateral_tolerance"),
            std::string::npos);
  EXPECT_NE(error({"search.depth_tolerance=0.5"}).find("search.depth_tolerance"),
            std::string::npos);
  EXPECT_NE(error({"search.depth_range=[3.0, -3.0]"}).find("search.depth_range"),
            std::string::npos);
  EXPECT_EQ(error({}), "");
  // [search] is not read by the other tasks.
  EXPECT_NE(error({"study.task=detection", "search.lateral_extent=2"}).find("[search]"),
            std::string::npos);
}

TEST(Xlsx, CrcAndArchiveLayout) {
  EXPECT_EQ(io::Crc32("123456789"), 0xCBF43926u);  // the zip CRC-32's check value
  const std::string bytes =
      io::XlsxBytes({{"Truth", {{"CaseID", 1.5}, {std::string("a&b"), 2.0}}}});
  EXPECT_EQ(bytes.substr(0, 4), std::string("PK\x03\x04", 4));
  EXPECT_NE(bytes.find("a&amp;b"), std::string::npos);
  EXPECT_NE(bytes.find("<v>1.5</v>"), std::string::npos);
  EXPECT_THROW(io::XlsxBytes({{"bad:name", {}}}), Error);
  EXPECT_THROW(io::XlsxBytes({{"Truth", {{HUGE_VAL}}}}), Error);
}

}  // namespace
}  // namespace stereobs::study
