#include "stereobs/object/object_model.h"

#include <gtest/gtest.h>
#include <hwy/targets.h>

#include <cmath>
#include <memory>
#include <vector>

#include "stereobs/core/parallel.h"
#include "stereobs/object/backgrounds.h"
#include "stereobs/object/signals.h"
#include "test_util.h"

namespace stereobs::object {
namespace {

using testing::As;
using testing::ErrorOf;
using testing::MakeConfig;
using testing::MakeModel;

Volume WithThreads(int threads, const ObjectModel& model, ImageKey key) {
  ThreadLimit limit(threads);
  return model.Generate(key);
}

TEST(ObjectModel, volumes_are_bit_identical_on_one_and_two_threads) {
  for (const auto& sets : std::vector<std::vector<std::string>>{
           {"volume.size=64"},
           {"volume.size=64", "volume.voxel_type=float32", "signal.type=gaussian"},
           {"volume.size=48", "background.type=lumpy", "background.lumpy.width=3"},
           {"volume.size=40", "background.type=clustered_lumpy",
            "background.clustered_lumpy.cluster_density=1300",  // 5 clusters in 40^3
            "background.clustered_lumpy.cutoff_radius=6"},
           {"volume.size=32", "imaging.blur_sigma=1.5", "imaging.noise_stddev=4"}}) {
    const ObjectModel model = MakeModel(sets);
    const ImageKey key{Hypothesis::kPresent, 3};
    EXPECT_EQ(WithThreads(1, model, key), WithThreads(2, model, key)) << sets.back();
  }
}

TEST(ObjectModel, one_image_regenerated_alone_equals_it_in_sequence) {
  const std::vector<std::string> sets = {"volume.size=32", "background.type=lumpy",
                                         "background.lumpy.width=2"};
  const ObjectModel a = MakeModel(sets);
  std::vector<Volume> sequence;
  for (uint32_t i = 0; i < 4; ++i) sequence.push_back(a.Generate({Hypothesis::kPresent, i}));
  const ObjectModel fresh = MakeModel(sets);
  EXPECT_EQ(fresh.Generate({Hypothesis::kPresent, 2}), sequence[2]);
  EXPECT_NE(sequence[1], sequence[2]);
}

TEST(ObjectModel, gray_fast_path_equals_reference_path_bit_for_bit) {
  for (const char* signal : {"sphere", "gaussian", "cube", "none"}) {
    const ObjectModel model =
        MakeModel({"volume.size=48", std::string("signal.type=") + signal, "signal.depth=20",
                   "signal.amplitude=37.3", "signal.size=5"});
    for (Hypothesis h : {Hypothesis::kPresent, Hypothesis::kAbsent}) {
      EXPECT_EQ(model.Generate({h, 9}), model.GenerateReference({h, 9})) << signal;
    }
  }
}

TEST(ObjectModel, signal_centre_follows_depth_and_offsets) {
  const ObjectModel model =
      MakeModel({"volume.size=64", "signal.depth=12", "signal.offset_x=3", "signal.offset_y=-2"});
  const auto c = model.signal()->Centre();
  EXPECT_DOUBLE_EQ(c[0], 31.5 + 3);  // (n - 1) / 2 + offset_x
  EXPECT_DOUBLE_EQ(c[1], 31.5 - 2);
  EXPECT_DOUBLE_EQ(c[2], 11.5);  // depth from the front face z = -n/2, minus half a voxel
}

// A noiseless background makes g = DC + s exactly, so the signal can be read off the voxels.
std::vector<std::string> Noiseless(const std::string& type) {
  return {"volume.size=40",
          "volume.voxel_type=float32",
          "background.white.stddev=0",
          "background.white.mean=100",
          "signal.type=" + type,
          "signal.amplitude=25",
          "signal.size=3.5",
          "signal.depth=15.5",
          "signal.offset_x=0.5",
          "signal.offset_y=-0.5"};
}

TEST(ObjectModel, sphere_is_inserted_exactly_at_voxels_within_its_radius) {
  const ObjectModel model = MakeModel(Noiseless("sphere"));
  const auto& g = As<float>(model.Generate({Hypothesis::kPresent, 0}));
  // Centre (20, 19, 15) in voxel coordinates: an integer voxel, radius 3.5.
  int64_t inside = 0;
  for (int64_t k = 0; k < 40; ++k)
    for (int64_t j = 0; j < 40; ++j)
      for (int64_t i = 0; i < 40; ++i) {
        const double di = static_cast<double>(i) - 20, dj = static_cast<double>(j) - 19,
                     dk = static_cast<double>(k) - 15;
        const double d2 = di * di + dj * dj + dk * dk;
        const float expected = d2 <= 3.5 * 3.5 ? 125.0f : 100.0f;
        ASSERT_EQ(g(i, j, k), expected) << i << " " << j << " " << k;
        inside += d2 <= 3.5 * 3.5;
      }
  EXPECT_EQ(inside, 179);  // lattice points within radius 3.5 of a lattice point
  const auto& absent = As<float>(model.Generate({Hypothesis::kAbsent, 0}));
  EXPECT_EQ(absent(20, 19, 15), 100.0f);
}

// The fraction of voxel (i, j, k) inside the ball, integrated another way than SphereSignal
// does: exactly along x, and a 256 x 256 midpoint rule across (y, z).
double BallFractionAlongX(const std::array<double, 3>& c, double r, int64_t i, int64_t j,
                          int64_t k) {
  constexpr int q = 256;
  double sum = 0;
  for (int a = 0; a < q; ++a)
    for (int b = 0; b < q; ++b) {
      const double y = static_cast<double>(j) + (a + 0.5) / q - 0.5 - c[1],
                   z = static_cast<double>(k) + (b + 0.5) / q - 0.5 - c[2];
      const double w2 = r * r - y * y - z * z;
      if (w2 <= 0) continue;
      const double w = std::sqrt(w2), x0 = static_cast<double>(i) - 0.5 - c[0],
                   x1 = static_cast<double>(i) + 0.5 - c[0];
      sum += std::max(0.0, std::min(x1, w) - std::max(x0, -w));
    }
  return sum / (q * q);
}

TEST(ObjectModel, partial_volume_sphere_holds_the_fraction_of_each_voxel_inside) {
  const Extent3 e{40, 40, 40};
  for (const auto& [centre, radius] : {std::pair{std::array<double, 3>{20.0, 19.0, 15.0}, 3.5},
                                       std::pair{std::array<double, 3>{20.37, 18.81, 15.52}, 4.0},
                                       std::pair{std::array<double, 3>{19.5, 19.5, 11.5}, 2.2}}) {
    SignalShape shape;
    shape.centre = centre;
    shape.amplitude = 1;
    shape.size = radius;
    shape.partial_volume = true;
    const SphereSignal sphere(shape);
    const VoxelBox box = sphere.Support(e);
    double volume = 0, worst = 0;
    for (int64_t k = box.lo[2]; k < box.hi[2]; ++k)
      for (int64_t j = box.lo[1]; j < box.hi[1]; ++j)
        for (int64_t i = box.lo[0]; i < box.hi[0]; ++i) {
          const double f = sphere.ValueAt(i, j, k);
          ASSERT_GE(f, 0.0);
          ASSERT_LE(f, 1.0 + 1e-12);
          volume += f;
          if (f > 0 && f < 1)
            worst = std::max(worst, std::fabs(f - BallFractionAlongX(centre, radius, i, j, k)));
        }
    EXPECT_NEAR(volume / (4.0 / 3.0 * M_PI * radius * radius * radius), 1.0, 5e-4) << radius;
    EXPECT_LT(worst, 0.005) << radius;
    EXPECT_GT(worst, 0.0);  // the boundary voxels were compared
    // Outside the support, nothing.
    EXPECT_EQ(sphere.ValueAt(box.lo[0] - 1, box.lo[1], box.lo[2]), 0.0);
  }
}

TEST(ObjectModel, partial_volume_signals_move_continuously_and_centre_sampled_ones_jump) {
  // Moving the centre by 1e-7 voxel along depth or across changes no voxel by more than a
  // few 1e-7 with partial volume; sampled at centres, a voxel switches on at once.
  auto largest_change = [](bool partial, const char* type, int axis) {
    SignalShape a;
    a.centre = {20.0, 19.0, 15.0};  // the surface passes through voxel centres (20, 19, 18)
    a.amplitude = 1;
    a.size = 3.0;
    a.partial_volume = partial;
    SignalShape b = a;
    b.centre[static_cast<size_t>(axis)] -= 1e-7;
    std::unique_ptr<Signal> sa, sb;
    if (std::string(type) == "sphere")
      sa = std::make_unique<SphereSignal>(a), sb = std::make_unique<SphereSignal>(b);
    else
      sa = std::make_unique<CubeSignal>(a), sb = std::make_unique<CubeSignal>(b);
    double change = 0;
    for (int64_t k = 8; k < 24; ++k)
      for (int64_t j = 12; j < 27; ++j)
        for (int64_t i = 12; i < 28; ++i)
          change = std::max(change, std::fabs(sa->ValueAt(i, j, k) - sb->ValueAt(i, j, k)));
    return change;
  };
  for (const char* type : {"sphere", "cube"}) {
    for (int axis = 0; axis < 3; ++axis) EXPECT_LT(largest_change(true, type, axis), 1e-5) << type;
    EXPECT_EQ(largest_change(false, type, 2), 1.0) << type;
  }
}

TEST(ObjectModel, partial_volume_cube_holds_its_exact_overlaps) {
  SignalShape shape;
  shape.centre = {20.3, 19.0, 15.75};
  shape.amplitude = 2;
  shape.size = 1.5;  // edge 3
  shape.partial_volume = true;
  const CubeSignal cube(shape);
  // x: [18.8, 21.8] covers voxel 19 ([18.5, 19.5]) by 0.7, voxel 22 ([21.5, 22.5]) by 0.3.
  EXPECT_NEAR(cube.ValueAt(19, 19, 15), 2 * 0.7 * 1 * 1, 1e-12);
  EXPECT_NEAR(cube.ValueAt(22, 19, 16), 2 * 0.3 * 1 * 1, 1e-12);
  // z: [14.25, 17.25]: voxel 14 by 0.25, voxel 17 by 0.75; y: [17.5, 20.5] whole voxels.
  EXPECT_NEAR(cube.ValueAt(22, 20, 14), 2 * 0.3 * 1 * 0.25, 1e-12);
  EXPECT_EQ(cube.ValueAt(22, 21, 14), 0.0);
  double total = 0;
  const VoxelBox box = cube.Support({40, 40, 40});
  for (int64_t k = box.lo[2]; k < box.hi[2]; ++k)
    for (int64_t j = box.lo[1]; j < box.hi[1]; ++j)
      for (int64_t i = box.lo[0]; i < box.hi[0]; ++i) total += cube.ValueAt(i, j, k);
  EXPECT_NEAR(total, 2 * 27.0, 1e-9);
}

TEST(ObjectModel, partial_volume_reaches_the_voxels_and_is_refused_for_the_gaussian) {
  std::vector<std::string> sets = Noiseless("sphere");
  sets.push_back("signal.sampling=partial_volume");
  const ObjectModel model = MakeModel(sets);
  const auto& g = As<float>(model.Generate({Hypothesis::kPresent, 0}));
  SignalShape shape;
  shape.centre = {20, 19, 15};
  shape.amplitude = 25;
  shape.size = 3.5;
  shape.partial_volume = true;
  const SphereSignal sphere(shape);
  for (int64_t i = 14; i < 27; ++i)
    EXPECT_FLOAT_EQ(g(i, 19, 15), static_cast<float>(100 + sphere.ValueAt(i, 19, 15))) << i;
  // The ball reaches x = 23.5: voxel 23 partly inside, voxel 24 not at all.
  EXPECT_GT(g(23, 19, 15), 100.0f);
  EXPECT_LT(g(23, 19, 15), 125.0f);
  EXPECT_EQ(g(24, 19, 15), 100.0f);
  std::vector<std::string> gaussian = Noiseless("gaussian");
  gaussian.push_back("signal.sampling=partial_volume");
  const std::string m = ErrorOf([&] { MakeModel(gaussian); });
  EXPECT_NE(m.find("signal.sampling"), std::string::npos) << m;
}

TEST(ObjectModel, gaussian_is_inserted_with_its_profile) {
  const ObjectModel model = MakeModel(Noiseless("gaussian"));
  const auto& g = As<float>(model.Generate({Hypothesis::kPresent, 0}));
  EXPECT_FLOAT_EQ(g(20, 19, 15), 125.0f);
  EXPECT_FLOAT_EQ(g(21, 19, 15), static_cast<float>(100 + 25 * std::exp(-1 / (2 * 3.5 * 3.5))));
  EXPECT_FLOAT_EQ(g(22, 21, 14), static_cast<float>(100 + 25 * std::exp(-9 / (2 * 3.5 * 3.5))));
  // Cut off beyond 6 sigma = 21 voxels.
  EXPECT_EQ(g(0, 19, 15), 100.0f);
}

TEST(ObjectModel, cube_is_inserted_at_voxels_within_its_half_edge) {
  const ObjectModel model = MakeModel(Noiseless("cube"));
  const auto& g = As<float>(model.Generate({Hypothesis::kPresent, 0}));
  EXPECT_EQ(g(23, 22, 18), 125.0f);  // |d| = 3 <= 3.5 on every axis
  EXPECT_EQ(g(24, 19, 15), 100.0f);  // 4 > 3.5
  EXPECT_EQ(g(16, 15, 12), 100.0f);
  EXPECT_EQ(g(17, 16, 12), 125.0f);
}

TEST(ObjectModel, signal_is_added_before_the_clip_and_round) {
  // b = 250, s = 20: 270 clips to 255; s = 0.4 on 100 rounds back to 100, 0.6 up to 101.
  ObjectModel clipped =
      MakeModel({"volume.size=16", "background.white.stddev=0", "background.white.mean=250",
                 "signal.amplitude=20", "signal.depth=8"});
  EXPECT_EQ(As<uint8_t>(clipped.Generate({Hypothesis::kPresent, 0}))(8, 8, 7), 255);
  for (const auto& [amplitude, expected] : {std::pair{0.4, 100}, {0.6, 101}, {-100.7, 0}}) {
    const ObjectModel m =
        MakeModel({"volume.size=16", "background.white.stddev=0", "background.white.mean=100",
                   "signal.amplitude=" + std::to_string(amplitude), "signal.depth=8"});
    EXPECT_EQ(As<uint8_t>(m.Generate({Hypothesis::kPresent, 0}))(8, 8, 7), expected) << amplitude;
  }
}

// The mean over many volumes of each volume's mean voxel value in the interior (at least
// `margin` voxels from every face), with its standard error across volumes.
struct InteriorMean {
  double mean, standard_error;
};
InteriorMean InteriorMeanOver(const ObjectModel& model, uint32_t volumes, int64_t margin) {
  std::vector<double> means;
  for (uint32_t v = 0; v < volumes; ++v) {
    const auto& g = As<float>(model.Generate({Hypothesis::kAbsent, v}));
    const Extent3 e = g.extent();
    double sum = 0, count = 0;
    for (int64_t k = margin; k < e.nz - margin; ++k)
      for (int64_t j = margin; j < e.ny - margin; ++j)
        for (int64_t i = margin; i < e.nx - margin; ++i) sum += g(i, j, k), ++count;
    means.push_back(sum / count);
  }
  double m = 0, var = 0;
  for (double x : means) m += x / volumes;
  for (double x : means) var += (x - m) * (x - m) / (volumes - 1);
  return {m, std::sqrt(var / volumes)};
}

TEST(ObjectModel, lumpy_mean_equals_its_analytic_value) {
  // E b = DC + Kbar a (2 pi s^2)^(3/2) / V away from the faces (lumps beyond a face are missing
  // there), Kbar = density V / 256^3. 60 volumes of 64^3 with s = 2 (density 19200: a mean lump
  // count of 300): the interior mean of each volume varies with its lump count, so the bound is
  // 5 standard errors of the mean over volumes.
  const double dc = 10, kbar = 19200.0 / 64, a = 50, s = 2, n = 64;
  const ObjectModel model =
      MakeModel({"volume.size=64", "volume.voxel_type=float32", "background.type=lumpy",
                 "background.lumpy.dc=10", "background.lumpy.density=19200",
                 "background.lumpy.amplitude=50", "background.lumpy.width=2", "signal.type=none"});
  const double analytic = dc + kbar * a * std::pow(2 * M_PI * s * s, 1.5) / (n * n * n);
  const InteriorMean got = InteriorMeanOver(model, 60, 10);  // margin 5 s
  EXPECT_NEAR(got.mean, analytic, 5 * got.standard_error) << "analytic " << analytic;
  EXPECT_LT(got.standard_error, 0.05 * (analytic - dc));  // the test can tell a wrong lump mass
}

TEST(ObjectModel, lumpy_defaults_have_the_documented_mean_and_spread) {
  // docs/volumes.md and examples/lumpy.toml quote these, for any volume size: the density is
  // per 256^3 voxels.
  const Config c = MakeConfig({});
  const double v = 256.0 * 256.0 * 256.0;
  const double kbar = c.GetFloat("background.lumpy.density"),
               a = c.GetFloat("background.lumpy.amplitude"),
               s = c.GetFloat("background.lumpy.width");
  EXPECT_NEAR(c.GetFloat("background.lumpy.dc") + kbar * a * std::pow(2 * M_PI * s * s, 1.5) / v,
              127.6, 0.05);
  EXPECT_NEAR(std::sqrt(kbar * a * a * std::pow(M_PI * s * s, 1.5) / v), 8.2, 0.05);
}

TEST(ObjectModel, lumpy_variance_equals_its_analytic_value) {
  // Var b = Kbar a^2 (pi s^2)^(3/2) / V at interior points (Campbell's theorem), estimated at
  // one interior voxel over 400 volumes; relative standard error about sqrt(2/400) = 7 %.
  // Density 153600 per 256^3: 300 lumps in 32^3.
  const double kbar = 300, a = 50, s = 2, n = 32;
  const ObjectModel model =
      MakeModel({"volume.size=32", "volume.voxel_type=float32", "background.type=lumpy",
                 "background.lumpy.dc=0", "background.lumpy.density=153600",
                 "background.lumpy.amplitude=50", "background.lumpy.width=2", "signal.type=none"});
  const double analytic = kbar * a * a * std::pow(M_PI * s * s, 1.5) / (n * n * n);
  std::vector<double> x;
  for (uint32_t v = 0; v < 400; ++v) {
    const auto& g = As<float>(model.Generate({Hypothesis::kAbsent, v}));
    x.push_back(g(16, 16, 16));
  }
  double m = 0, var = 0;
  for (double value : x) m += value / 400;
  for (double value : x) var += (value - m) * (value - m) / 399;
  EXPECT_NEAR(var, analytic, 0.3 * analytic);
}

TEST(ObjectModel, clustered_lumpy_mean_equals_its_analytic_value) {
  // E b = DC + a Kbar Nbar I / V away from the faces, I the integral of one blob, found here by
  // summing the blob profile on a grid 8 times finer than the voxels.
  ClusteredLumpyParams p;
  p.dc = 5;
  p.amplitude = 10;
  p.cluster_density = 20 * 64;  // 20 clusters in the 64^3 volume
  p.blobs_per_cluster = 8;
  p.cluster_spread = 2;
  p.blob_length = {3, 1.5, 1.5};
  p.alpha = 2.1;
  p.beta = 0.5;
  p.cutoff_radius = 5;
  const ClusteredLumpyBackground background(p, 1);
  double integral = 0;
  const double h = 0.125;
  for (double z = -5 + h / 2; z < 5; z += h)
    for (double y = -5 + h / 2; y < 5; y += h)
      for (double x = -5 + h / 2; x < 5; x += h) integral += background.BlobProfile(x, y, z);
  integral *= h * h * h;
  const double n = 64, kbar = p.cluster_density * (n * n * n) / (256.0 * 256.0 * 256.0);
  const double analytic = p.dc + p.amplitude * kbar * p.blobs_per_cluster * integral / (n * n * n);
  const ObjectModel model =
      MakeModel({"volume.size=64", "volume.voxel_type=float32", "background.type=clustered_lumpy",
                 "background.clustered_lumpy.dc=5", "background.clustered_lumpy.amplitude=10",
                 "background.clustered_lumpy.cluster_density=1280",
                 "background.clustered_lumpy.blobs_per_cluster=8",
                 "background.clustered_lumpy.cluster_spread=2",
                 "background.clustered_lumpy.blob_length=[3, 1.5, 1.5]",
                 "background.clustered_lumpy.cutoff_radius=5", "signal.type=none"});
  const InteriorMean got = InteriorMeanOver(model, 60, 13);  // margin: cutoff + 4 sigma
  EXPECT_NEAR(got.mean, analytic, 5 * got.standard_error + 0.01 * (analytic - p.dc))
      << "analytic " << analytic;
}

TEST(ObjectModel, clustered_blob_follows_bochud_profile_along_its_axes) {
  ClusteredLumpyParams p;
  p.blob_length = {5, 2, 2};
  p.alpha = 2.1;
  p.beta = 0.5;
  p.cutoff_radius = 20;
  const ClusteredLumpyBackground b(p, 1);
  // Along an axis L is that semi-axis: l = exp(-alpha r^beta / L).
  EXPECT_NEAR(b.BlobProfile(4, 0, 0), std::exp(-2.1 * std::sqrt(4.0) / 5), 1e-15);
  EXPECT_NEAR(b.BlobProfile(0, 4, 0), std::exp(-2.1 * std::sqrt(4.0) / 2), 1e-15);
  EXPECT_EQ(b.BlobProfile(0, 0, 0), 1.0);
  EXPECT_EQ(b.BlobProfile(21, 0, 0), 0.0);
}

TEST(ObjectModel, clustered_blob_rows_in_simd_lanes_are_the_single_profile_bit_for_bit) {
  ClusteredLumpyParams p;
  const ClusteredLumpyBackground b(p, 1);
  // A rotation's first column and a row's offset, and columns through the centre (dx = 0 at
  // fu = fv = fw = 0 is the profile's rho = 0 case), on every instruction set.
  const float c = 0.48f, s = 0.877f;
  const std::array<float, 3> r = {c, s, 0.0f};
  std::vector<float> dx;
  for (int i = -13; i <= 13; ++i) dx.push_back(static_cast<float>(i) + 0.25f * (i % 3 == 0));
  const int64_t supported = hwy::SupportedTargets();
  int tried = 0;
  for (int64_t target = 1; target != 0 && target <= supported; target <<= 1) {
    if ((supported & target) == 0) continue;
    hwy::SetSupportedTargetsForTest(target);
    for (const std::array<float, 3> f : {std::array<float, 3>{0, 0, 0}, {1.5f, -2.25f, 0.75f}}) {
      const BlobRow row{f[0], f[1], f[2], r, {1 / 5.0f, 1 / 2.0f, 1 / 2.0f}, 2.1f};
      for (size_t n = 0; n <= dx.size(); ++n) {
        std::vector<float> exponent(n);
        BlobExponents(row, dx.data(), static_cast<int64_t>(n), exponent.data());
        for (size_t i = 0; i < n; ++i)
          ASSERT_EQ(std::exp(exponent[i]),
                    b.FastProfile(f[0] + r[0] * dx[i], f[1] + r[1] * dx[i], f[2] + r[2] * dx[i]))
              << hwy::TargetName(target) << " dx " << dx[i];
      }
    }
    ++tried;
  }
  hwy::SetSupportedTargetsForTest(0);
  EXPECT_GE(tried, 2);
}

TEST(ObjectModel, blur_spreads_a_point_into_the_normalized_gaussian) {
  Grid3<double> field(Extent3{21, 21, 21}, 0.0);
  field(10, 10, 10) = 1.0;
  GaussianBlur(field, 1.5);
  double total = 0;
  for (int64_t n = 0; n < field.size(); ++n) total += field[n];
  EXPECT_NEAR(total, 1.0, 1e-12);
  // Separable: the ratio between neighbours is the 1D kernel's, exp(-(2t+1)/(2 sigma^2)).
  EXPECT_NEAR(field(11, 10, 10) / field(10, 10, 10), std::exp(-1 / (2 * 2.25)), 1e-12);
  EXPECT_NEAR(field(10, 12, 10) / field(10, 10, 10), std::exp(-4 / (2 * 2.25)), 1e-12);
  EXPECT_NEAR(field(10, 10, 9), field(11, 10, 10), 1e-15);
}

TEST(ObjectModel, blur_keeps_a_constant_volume_constant) {
  Grid3<double> field(Extent3{9, 7, 5}, 3.25);
  GaussianBlur(field, 2.0);
  for (int64_t n = 0; n < field.size(); ++n) ASSERT_NEAR(field[n], 3.25, 1e-12);
}

TEST(ObjectModel, imaging_noise_adds_its_variance) {
  const ObjectModel model =
      MakeModel({"volume.size=64", "volume.voxel_type=float32", "background.white.stddev=0",
                 "background.white.mean=50", "imaging.noise_stddev=5", "signal.type=none"});
  const VolumeStats s = ComputeStats(model.Generate({Hypothesis::kAbsent, 0}));
  const double n = static_cast<double>(s.count);
  EXPECT_NEAR(s.mean, 50, 5 * 5 / std::sqrt(n));
  EXPECT_NEAR(s.variance, 25, 5 * 25 * std::sqrt(2 / n));
}

TEST(ObjectModel, stats_of_a_known_volume) {
  Grid3<uint8_t> g(Extent3{2, 2, 1});
  g[0] = 0, g[1] = 10, g[2] = 20, g[3] = 30;
  const VolumeStats s = ComputeStats(Volume(g));
  EXPECT_EQ(s.count, 4);
  EXPECT_DOUBLE_EQ(s.mean, 15);
  EXPECT_DOUBLE_EQ(s.variance, 125);
  EXPECT_EQ(s.min, 0);
  EXPECT_EQ(s.max, 30);
  Grid3<float> f(Extent3{2, 1, 2});
  f[0] = -1.5f, f[1] = 0.5f, f[2] = 2.5f, f[3] = 4.5f;
  const VolumeStats t = ComputeStats(Volume(f));
  EXPECT_DOUBLE_EQ(t.mean, 1.5);
  EXPECT_DOUBLE_EQ(t.variance, 5);
  EXPECT_EQ(t.min, -1.5);
  EXPECT_EQ(t.max, 4.5);
}

TEST(ObjectConfig, signal_outside_the_volume_is_an_error_naming_the_field) {
  std::string m = ErrorOf([] { MakeModel({"volume.size=32", "signal.depth=40"}); });
  EXPECT_NE(m.find("--set signal.depth=40: signal.depth = 40.0: the signal centre must lie inside"),
            std::string::npos)
      << m;
  m = ErrorOf([] { MakeModel({"volume.size=32", "signal.offset_x=-16"}); });
  EXPECT_NE(m.find("|offset_x| < 16"), std::string::npos) << m;
  // The default depth (12) does not fit an 8-voxel volume: say it is the default.
  m = ErrorOf([] { MakeModel({"volume.size=8"}); });
  EXPECT_NE(m.find("signal.depth = 12.0 (the default)"), std::string::npos) << m;
}

TEST(ObjectConfig, volume_too_large_for_memory_says_how_much_it_needs) {
  const std::string m = ErrorOf([] {
    MakeModel({"volume.size=4096", "volume.voxel_type=float32"});
  });
  EXPECT_NE(m.find("one volume needs 768.0 GiB of memory, but only"), std::string::npos) << m;
}

TEST(ObjectConfig, mersenne_twister_needs_white_noise) {
  const std::string m = ErrorOf([] {
    MakeModel({"background.type=lumpy"}, {1, RandomEngine::kMt19937});
  });
  EXPECT_NE(m.find("background.type"), std::string::npos) << m;
  EXPECT_NE(m.find("study.rng"), std::string::npos) << m;
}

TEST(ObjectConfig, file_background_needs_an_existing_file) {
  std::string m = ErrorOf([] { MakeModel({"background.type=file"}); });
  EXPECT_NE(m.find("background.file.path"), std::string::npos) << m;
  m = ErrorOf([] { MakeModel({"background.type=file", "background.file.path=/no/such.nii"}); });
  EXPECT_NE(m.find("no such file"), std::string::npos) << m;
}

}  // namespace
}  // namespace stereobs::object

namespace stereobs::object {
namespace {

using testing::As;
using testing::MakeConfig;
using testing::MakeModel;

// The voxels of `box` of a whole volume.
template <typename T>
Grid3<T> CropOf(const Grid3<T>& g, const VoxelBox& b) {
  Grid3<T> out(Extent3{b.hi[0] - b.lo[0], b.hi[1] - b.lo[1], b.hi[2] - b.lo[2]});
  for (int64_t k = b.lo[2]; k < b.hi[2]; ++k)
    for (int64_t j = b.lo[1]; j < b.hi[1]; ++j)
      for (int64_t i = b.lo[0]; i < b.hi[0]; ++i)
        out(i - b.lo[0], j - b.lo[1], k - b.lo[2]) = g(i, j, k);
  out.PlaceIn(b.lo, g.extent());
  return out;
}

TEST(ObjectModel, a_region_alone_equals_that_region_of_the_whole_volume_for_every_background) {
  const VoxelBox box{{7, 20, 0}, {29, 33, 48}};  // a ray footprint's shape: the whole depth
  for (const auto& sets : std::vector<std::vector<std::string>>{
           {"background.type=lumpy", "background.lumpy.width=3"},
           {"background.type=lumpy", "volume.voxel_type=float32", "imaging.noise_stddev=5"},
           {"background.type=clustered_lumpy", "background.clustered_lumpy.cutoff_radius=6"},
           // 8-bit regions are made slice by slice (ObjectModel::GrayRegion): with noise, the
           // blobs' scalar exponents (beta other than 1/2), the Mersenne Twister's region.
           {"background.type=lumpy", "background.lumpy.width=3", "imaging.noise_stddev=4"},
           {"background.type=clustered_lumpy", "background.clustered_lumpy.cutoff_radius=6",
            "background.clustered_lumpy.beta=0.7", "imaging.noise_stddev=4"},
           {"imaging.noise_stddev=3", "mt19937"},
           {"volume.voxel_type=float32", "signal.type=gaussian"},
           {"imaging.noise_stddev=3"},
           {"imaging.blur_sigma=1.0"}}) {
    std::vector<std::string> all = {"volume.size=48"};
    all.insert(all.end(), sets.begin(), sets.end());
    Randomness randomness;
    if (all.back() == "mt19937") {
      all.pop_back();
      randomness.engine = RandomEngine::kMt19937;
    }
    const ObjectModel model = MakeModel(all, randomness);
    for (const ImageKey key : {ImageKey{Hypothesis::kPresent, 4}, ImageKey{Hypothesis::kAbsent, 9}})
      std::visit(
          [&](const auto& whole) {
            using T = typename std::decay_t<decltype(whole)>::value_type;
            const Volume region = model.GenerateRegion(key, box);
            EXPECT_EQ(std::get<Grid3<T>>(region), CropOf(whole, box)) << all.back();
          },
          model.Generate(key));
  }
}

TEST(ObjectModel, lumps_are_a_density_so_a_smaller_volume_keeps_the_statistics) {
  // The mean over many volumes' interiors is DC + density a (2 pi s^2)^(3/2) / 256^3 for any
  // volume size: 64^3 and 96^3 both give the documented 127.6 within their errors.
  for (const int n : {64, 96}) {
    const ObjectModel model =
        MakeModel({"volume.size=" + std::to_string(n), "volume.voxel_type=float32",
                   "background.type=lumpy", "signal.type=none"});
    double sum = 0, sum2 = 0;
    const int volumes = 40;
    for (uint32_t v = 0; v < volumes; ++v) {
      const auto g = As<float>(model.Generate({Hypothesis::kAbsent, v}));
      double m = 0;
      int64_t count = 0;
      for (int64_t k = 24; k < n - 24; ++k)  // beyond 3 lump widths of the faces
        for (int64_t j = 24; j < n - 24; ++j)
          for (int64_t i = 24; i < n - 24; ++i) m += g(i, j, k), ++count;
      m /= static_cast<double>(count);
      sum += m, sum2 += m * m;
    }
    const double mean = sum / volumes;
    const double se = std::sqrt((sum2 / volumes - mean * mean) / (volumes - 1));
    EXPECT_NEAR(mean, 127.6, 5 * se + 0.05) << n;
  }
}

TEST(ObjectModel, clipped_voxels_are_counted) {
  // Lumps so strong that many voxels exceed 255.
  const ObjectModel model =
      MakeModel({"volume.size=32", "background.type=lumpy", "background.lumpy.amplitude=400",
                 "background.lumpy.density=100000", "signal.type=none"});
  ObjectModel::Clipping c;
  const auto g = As<uint8_t>(model.Generate({Hypothesis::kAbsent, 0}, nullptr, &c));
  int64_t at_top = 0;
  for (int64_t n = 0; n < g.size(); ++n) at_top += g[n] == 255;
  EXPECT_EQ(c.voxels, 32 * 32 * 32);
  EXPECT_GT(c.clipped, 0);
  EXPECT_LE(c.clipped, at_top);  // every clipped voxel is 255 here (none fall below 0)
  // White noise by its table counts the same voxels as the reference chain.
  const ObjectModel white = MakeModel({"volume.size=32", "background.white.stddev=90"});
  const ObjectModel reference =
      MakeModel({"volume.size=32", "background.white.stddev=90", "imaging.noise_stddev=1e-300"});
  ObjectModel::Clipping fast, slow;
  white.Generate({Hypothesis::kAbsent, 1}, nullptr, &fast);
  reference.Generate({Hypothesis::kAbsent, 1}, nullptr, &slow);
  EXPECT_GT(fast.clipped, 100);
  EXPECT_EQ(fast.clipped, slow.clipped);
  EXPECT_EQ(fast.voxels, slow.voxels);
}

TEST(ObjectConfig, the_old_lump_count_keys_say_what_replaced_them) {
  const std::string m = testing::ErrorOf([] { MakeConfig({"background.lumpy.mean_count=10"}); });
  EXPECT_NE(m.find("use background.lumpy.density"), std::string::npos) << m;
  const std::string c =
      testing::ErrorOf([] { MakeConfig({"background.clustered_lumpy.cluster_count=10"}); });
  EXPECT_NE(c.find("cluster_density"), std::string::npos) << c;
}

}  // namespace
}  // namespace stereobs::object
