#include "stereobs/render/ray_caster.h"

#include <gtest/gtest.h>
#include <hwy/targets.h>

#include <cmath>

#include "stereobs/core/parallel.h"
#include "stereobs/core/test_support.h"
#include "stereobs/object/object_config.h"
#include "stereobs/render/packet_caster.h"
#include "stereobs/render/ray_box.h"
#include "stereobs/render/render_config.h"
#include "stereobs/render/transfer_functions.h"
#include "stereobs/render/transmittance.h"

namespace stereobs::render {
namespace {

using stereobs::testing::ErrorOf;

// The object and render stages' keys alone.
Config StageConfig(const std::vector<std::string>& sets) {
  return stereobs::testing::ConfigOf(
      stereobs::testing::StageSchema<object::AddObjectKeys, AddRenderKeys>(), sets);
}

// A small scene: a 32^3 volume seen whole by 48 x 48 eyes.
RigParams SmallRig(double eye_separation = 0) {
  RigParams p;
  p.width = 48;
  p.height = 48;
  p.fov_y = Radians(30);
  p.focal_distance = 96;
  p.eye_separation = eye_separation;
  return p;
}

RenderSettings Settings(CompositeMode mode = CompositeMode::kFrontToBack, double termination = 0) {
  RenderSettings s;
  s.step = 0.25;
  s.mode = mode;
  s.termination = termination;
  return s;
}

object::Volume Constant(float v, int64_t n = 32) { return Grid3<float>(Extent3{n, n, n}, v); }

object::Volume Noise(int64_t n = 32, uint32_t index = 0) {
  const Config c = StageConfig({"volume.size=" + std::to_string(n), "signal.type=none"});
  return object::CreateObjectModel(c, {}).Generate({object::Hypothesis::kAbsent, index});
}

// The chord of a ray through the front face z = -n/2 and the back face z = n/2, when it meets
// both within the box's x and y range; -1 otherwise.
double ThroughChord(const Ray& ray, double n) {
  const double t0 = (-n / 2 - ray.origin.z) / ray.direction.z;
  const double t1 = (n / 2 - ray.origin.z) / ray.direction.z;
  for (double t : {t0, t1}) {
    const Vec3 p = ray.origin + ray.direction * t;
    if (std::fabs(p.x) > n / 2 || std::fabs(p.y) > n / 2) return -1;
  }
  return t1 - t0;
}

TEST(RayCaster, constant_volume_composites_to_the_closed_form) {
  const float v = 100;
  const RayCaster caster(Settings(), std::make_shared<PaperTransfer>(0.05f));
  const Camera cam = StereoRig(SmallRig()).Mono();
  const Image<float> image = caster.Render(Constant(v), cam);
  const double c = v / 255.0, alpha = 0.05 * c;
  int checked = 0;
  for (int64_t y = 0; y < cam.height(); ++y)
    for (int64_t x = 0; x < cam.width(); ++x) {
      const Ray ray = cam.PixelRay(static_cast<double>(x) + 0.5, static_cast<double>(y) + 0.5);
      const double chord = ThroughChord(ray, 32);
      if (chord < 0) continue;
      const double n = std::ceil(chord / 0.25 - 0.5);  // samples with (m + 1/2) step < chord
      EXPECT_NEAR(image(x, y), c * (1 - std::pow(1 - alpha, n)), 2e-6) << x << " " << y;
      ++checked;
    }
  EXPECT_GT(checked, 400);
}

TEST(RayCaster, rays_that_miss_the_volume_are_black) {
  const RayCaster caster(Settings(), std::make_shared<PaperTransfer>(0.05f));
  const Camera cam = StereoRig(SmallRig()).Mono();
  const Image<float> image = caster.Render(Constant(200), cam);
  EXPECT_EQ(image(0, 0), 0.0f);  // a corner of the view lies outside the volume
  EXPECT_GT(image(24, 24), 0.0f);
}

TEST(RayCaster, xray_mode_is_the_chord_length_times_the_value) {
  const float v = 77;
  const RayCaster caster(Settings(CompositeMode::kXray), std::make_shared<PaperTransfer>(0.05f));
  const Camera cam = StereoRig(SmallRig()).Mono();
  const Image<float> image = caster.Render(Constant(v), cam);
  for (int64_t y = 0; y < cam.height(); y += 3)
    for (int64_t x = 0; x < cam.width(); x += 3) {
      const Ray ray = cam.PixelRay(static_cast<double>(x) + 0.5, static_cast<double>(y) + 0.5);
      const double chord = ThroughChord(ray, 32);
      if (chord < 0) continue;
      // Midpoint samples: n step is within step/2 of the chord.
      EXPECT_NEAR(image(x, y), v * chord, v * 0.125 + 1e-3) << x << " " << y;
      EXPECT_NEAR(image(x, y), v * 0.25 * std::ceil(chord / 0.25 - 0.5), 2e-3);
    }
}

TEST(RayCaster, xray_mode_is_linear_in_the_voxels) {
  const auto a = std::get<Grid3<uint8_t>>(Noise(32, 0)), b = std::get<Grid3<uint8_t>>(Noise(32, 1));
  Grid3<float> fa(a.extent()), fb(a.extent()), mix(a.extent());
  for (int64_t n = 0; n < a.size(); ++n) {
    fa[n] = a[n];
    fb[n] = b[n];
    mix[n] = 2.0f * a[n] - 0.5f * b[n];
  }
  const RayCaster caster(Settings(CompositeMode::kXray), std::make_shared<PaperTransfer>(0.05f));
  const Camera cam = StereoRig(SmallRig()).Mono();
  const Image<float> ia = caster.Render(fa, cam), ib = caster.Render(fb, cam),
                     im = caster.Render(mix, cam);
  for (int64_t y = 0; y < 48; ++y)
    for (int64_t x = 0; x < 48; ++x)
      ASSERT_NEAR(im(x, y), 2 * ia(x, y) - 0.5 * ib(x, y), 1e-5 * (std::fabs(ia(x, y)) + 1));
}

TEST(RayCaster, maximum_mode_finds_the_brightest_voxel) {
  Grid3<float> g(Extent3{32, 32, 32}, 10.0f);
  g(16, 16, 20) = 200.0f;
  RenderSettings s = Settings(CompositeMode::kMaximum);
  s.sampling = Sampling::kNearest;
  const RayCaster caster(s, std::make_shared<PaperTransfer>(0.05f));
  const Camera cam = StereoRig(SmallRig()).Mono();
  const Image<float> image = caster.Render(g, cam);
  // The voxel's centre (world 0.5, 0.5, 4.5) projects into the image; its pixel sees it.
  const auto p = cam.Project({0.5, 0.5, 4.5});
  EXPECT_FLOAT_EQ(image(static_cast<int64_t>(p[0]), static_cast<int64_t>(p[1])), 200.0f / 255);
  EXPECT_FLOAT_EQ(image(5 + 8, 5 + 8), 10.0f / 255);
}

TEST(RayCaster, off_axis_and_parallel_trim_give_the_same_pixels_for_whole_delta) {
  RigParams p = SmallRig();
  // e for delta = 6 pixels exactly.
  p.eye_separation = 6 * 2 * p.focal_distance * std::tan(StereoRig(p).HorizontalFov() / 2) /
                     static_cast<double>(p.width);
  ASSERT_NEAR(StereoRig(p).Delta(), 6, 1e-9);
  const object::Volume volume = Noise();
  const RayCaster caster(Settings(CompositeMode::kFrontToBack, 1e-6),
                         std::make_shared<PaperTransfer>(0.05f));
  p.method = StereoMethod::kOffAxis;
  const StereoPair off = caster.RenderStereo(volume, StereoRig(p));
  p.method = StereoMethod::kParallelTrim;
  const StereoPair par = caster.RenderStereo(volume, StereoRig(p));
  double worst = 0;
  for (int64_t y = 0; y < 48; ++y)
    for (int64_t x = 0; x < 48; ++x) {
      worst = std::max<double>(worst, std::fabs(off.left(x, y) - par.left(x, y)));
      worst = std::max<double>(worst, std::fabs(off.right(x, y) - par.right(x, y)));
    }
  // The same rays, computed by two formulas: only rounding differs.
  EXPECT_LT(worst, 1e-5);
}

TEST(RayCaster, volume_symmetric_about_x_zero_gives_mirror_image_views) {
  auto g = std::get<Grid3<uint8_t>>(Noise());
  for (int64_t k = 0; k < 32; ++k)
    for (int64_t j = 0; j < 32; ++j)
      for (int64_t i = 0; i < 16; ++i) g(31 - i, j, k) = g(i, j, k);
  const RayCaster caster(Settings(CompositeMode::kFrontToBack, 1e-6),
                         std::make_shared<PaperTransfer>(0.05f));
  const StereoPair pair = caster.RenderStereo(g, StereoRig(SmallRig(20)));
  double worst = 0;
  for (int64_t y = 0; y < 48; ++y)
    for (int64_t x = 0; x < 48; ++x)
      worst = std::max<double>(worst, std::fabs(pair.left(x, y) - pair.right(47 - x, y)));
  EXPECT_LT(worst, 1e-5);
  EXPECT_NE(pair.left, pair.right);  // and the views do differ
}

TEST(RayCaster, early_termination_changes_no_pixel_by_more_than_its_threshold) {
  // 96 voxels deep: 384 samples leave a transmittance of about 6e-5, so rays do stop early.
  const object::Volume volume = Noise(96);
  const Camera cam = StereoRig(SmallRig()).Mono();
  for (double threshold : {1e-2, 1e-3}) {
    RenderCounters full_counters, early_counters;
    const Image<float> full =
        RayCaster(Settings(CompositeMode::kFrontToBack, 0), std::make_shared<PaperTransfer>(0.05f))
            .Render(volume, cam, &full_counters);
    const Image<float> early = RayCaster(Settings(CompositeMode::kFrontToBack, threshold),
                                         std::make_shared<PaperTransfer>(0.05f))
                                   .Render(volume, cam, &early_counters);
    for (int64_t n = 0; n < full.size(); ++n)
      ASSERT_LE(std::fabs(full.data()[n] - early.data()[n]), threshold + 1e-6);
    EXPECT_GT(early_counters.samples_saved, 0);
    EXPECT_EQ(early_counters.samples + early_counters.samples_saved, full_counters.samples);
    EXPECT_EQ(full_counters.samples_saved, 0);
  }
}

TEST(RayCaster, counters_count_rays_and_samples) {
  const Camera cam = StereoRig(SmallRig()).Mono();
  RenderCounters c;
  RayCaster(Settings(), std::make_shared<PaperTransfer>(0.05f)).Render(Constant(10), cam, &c);
  EXPECT_EQ(c.rays, 48 * 48);
  int64_t hits = 0, samples = 0;
  for (int64_t y = 0; y < 48; ++y)
    for (int64_t x = 0; x < 48; ++x) {
      const Ray ray = cam.PixelRay(static_cast<double>(x) + 0.5, static_cast<double>(y) + 0.5);
      const Interval i = IntersectBox(ray, VolumeBox(32, 32, 32));
      hits += i.hit;
      if (i.hit) samples += SampleCount(i.exit - i.enter, 0.25);
    }
  EXPECT_EQ(c.rays_hit, hits);
  EXPECT_EQ(c.samples, samples);
}

TEST(RayCaster, simd_packets_equal_the_scalar_loop_bit_for_bit) {
  // Noise deep enough for early termination, rays that miss, odd image widths (partial
  // packets), both eyes.
  const object::Volume volume = Noise(96, 4);
  for (int64_t width : {48, 37}) {
    RigParams p = SmallRig(14);
    p.width = width;
    const StereoRig rig(p);
    RenderSettings fast = Settings(CompositeMode::kFrontToBack, 1e-4), slow = fast;
    slow.simd = false;
    RenderCounters fast_counters, slow_counters;
    const auto tf = std::make_shared<PaperTransfer>(0.05f);
    const StereoPair a = RayCaster(fast, tf).RenderStereo(volume, rig, &fast_counters);
    const StereoPair b = RayCaster(slow, tf).RenderStereo(volume, rig, &slow_counters);
    EXPECT_EQ(a.left, b.left) << width;
    EXPECT_EQ(a.right, b.right) << width;
    EXPECT_EQ(fast_counters.samples, slow_counters.samples);
    EXPECT_EQ(fast_counters.samples_saved, slow_counters.samples_saved);
    EXPECT_GT(fast_counters.samples_saved, 0);
  }
}

TEST(RayCaster, every_simd_target_equals_the_scalar_loop) {
  // The packets are compiled for several instruction sets; each one the processor has must give
  // the scalar loop's pixels.
  const object::Volume volume = Noise(64, 2);
  const StereoRig rig(SmallRig(8));
  RenderSettings fast = Settings(CompositeMode::kFrontToBack, 1e-6), slow = fast;
  slow.simd = false;
  const auto tf = std::make_shared<PaperTransfer>(0.05f);
  const StereoPair reference = RayCaster(slow, tf).RenderStereo(volume, rig);
  const int64_t supported = hwy::SupportedTargets();
  int tried = 0;
  for (int64_t target = 1; target != 0 && target <= supported; target <<= 1) {
    if ((supported & target) == 0) continue;
    hwy::SetSupportedTargetsForTest(target);
    const StereoPair a = RayCaster(fast, tf).RenderStereo(volume, rig);
    EXPECT_EQ(a.left, reference.left) << PacketTarget();
    EXPECT_EQ(a.right, reference.right) << PacketTarget();
    ++tried;
  }
  hwy::SetSupportedTargetsForTest(0);
  EXPECT_GE(tried, 2);  // at least one SIMD target and the portable fallback
}

TEST(RayCaster, images_are_identical_on_one_and_two_threads) {
  const object::Volume volume = Noise();
  const RayCaster caster(Settings(CompositeMode::kFrontToBack, 1e-6),
                         std::make_shared<PaperTransfer>(0.05f));
  const StereoRig rig(SmallRig(10));
  StereoPair one, two;
  {
    ThreadLimit limit(1);
    one = caster.RenderStereo(volume, rig);
  }
  {
    ThreadLimit limit(2);
    two = caster.RenderStereo(volume, rig);
  }
  EXPECT_EQ(one.left, two.left);
  EXPECT_EQ(one.right, two.right);
}

TEST(RayCaster, a_signal_in_front_raises_the_pixels_where_it_projects) {
  const std::vector<std::string> sets = {
      "volume.size=32",          "background.white.stddev=0", "background.white.mean=100",
      "signal.type=sphere",      "signal.amplitude=100",      "signal.size=3",
      "signal.depth=6",          "signal.offset_x=5",         "camera.width=48",
      "camera.height=48",        "camera.fov_y=30",           "camera.focal_distance=96",
      "camera.eye_separation=10"};
  const Config config = StageConfig(sets);
  const object::ObjectModel model = object::CreateObjectModel(config, {});
  const RenderSetup setup = CreateRenderSetup(config, model.extent());
  const StereoPair with =
      setup.caster.RenderStereo(model.Generate({object::Hypothesis::kPresent, 0}), setup.rig);
  const StereoPair without =
      setup.caster.RenderStereo(model.Generate({object::Hypothesis::kAbsent, 0}), setup.rig);
  const Vec3 centre{5.0, 0.0, -16.0 + 6.0};  // world: offset_x 5, depth 6 from z = -16
  for (const auto& [eye, present, absent] : {std::tuple{Eye::kLeft, &with.left, &without.left},
                                             {Eye::kRight, &with.right, &without.right}}) {
    const auto p = setup.rig.OffAxisEye(eye).Project(centre);
    const int64_t x = static_cast<int64_t>(p[0]), y = static_cast<int64_t>(p[1]);
    EXPECT_GT((*present)(x, y), (*absent)(x, y) + 0.05f);
    EXPECT_EQ((*present)(2, 24), (*absent)(2, 24));  // far from the signal: untouched
  }
}

TEST(RayCaster, transmittance_of_a_constant_volume_is_the_power_law) {
  const RenderSettings s = Settings();
  const PaperTransfer tf(0.05f);
  const TransmittanceProfile t =
      MeasureTransmittance(Constant(128, 64), StereoRig(SmallRig()).Mono(), s, tf, 4);
  const double tau = 1 - 0.05 * 128 / 255.0;
  EXPECT_NEAR(t.per_sample, tau, 1e-7);
  ASSERT_GT(t.depth.size(), 30u);
  for (size_t d = 0; d < 30; ++d) {
    EXPECT_NEAR(t.measured[d], std::pow(tau, 4.0 * static_cast<double>(d)), 1e-6) << d;
    EXPECT_NEAR(t.independent[d], t.measured[d], 1e-6);
  }
  // 1/e after -1 / (4 ln tau) = 9.8 voxels: the first whole depth below is 10.
  EXPECT_EQ(t.depth_1_over_e, 10);
  // 1 % after -ln(100) / (4 ln tau) = 45.3 voxels (docs/rendering.md).
  EXPECT_EQ(t.depth_1_percent, 46);
  EXPECT_EQ(t.rays, 16);
}

TEST(TransferFunction, papers_and_tables_and_opacity_correction) {
  const PaperTransfer paper(0.05f);
  EXPECT_FLOAT_EQ(paper(255).color, 1.0f);
  EXPECT_FLOAT_EQ(paper(255).opacity, 0.05f);
  EXPECT_FLOAT_EQ(paper(51).opacity, 0.01f);
  const TableTransfer table({0, 100, 200}, {0, 0.5f, 1}, {0, 0.1f, 0.1f});
  EXPECT_FLOAT_EQ(table(50).color, 0.25f);
  EXPECT_FLOAT_EQ(table(150).opacity, 0.1f);
  EXPECT_FLOAT_EQ(table(250).color, 1.0f);
  EXPECT_FLOAT_EQ(table(-5).opacity, 0.0f);
  auto inner = std::make_shared<PaperTransfer>(0.05f);
  EXPECT_FLOAT_EQ(OpacityCorrected(inner, 0.25, 0.25)(255).opacity, 0.05f);
  EXPECT_FLOAT_EQ(OpacityCorrected(inner, 0.5, 0.25)(255).opacity, 1 - 0.95f * 0.95f);
}

TEST(RenderConfig, bad_cameras_and_steps_are_errors_naming_the_field) {
  auto error = [](std::vector<std::string> sets) {
    return ErrorOf([&] {
      const Config c = StageConfig(sets);
      CreateRenderSetup(c, {256, 256, 256});
    });
  };
  std::string m = error({"camera.focal_distance=100"});
  EXPECT_NE(m.find("camera.focal_distance = 100.0: the eyes at z = -100 would be inside"),
            std::string::npos)
      << m;
  m = error({"render.step=0.0001"});
  EXPECT_NE(m.find("render.step"), std::string::npos) << m;
  EXPECT_NE(m.find("samples per ray"), std::string::npos) << m;
  m = error({"camera.method=parallel_trim"});
  EXPECT_NE(m.find("parallel_trim needs a whole number of pixels"), std::string::npos) << m;
  m = error({"camera.stereo_angle=5", "camera.eye_separation=3"});
  EXPECT_NE(m.find("either camera.stereo_angle or camera.eye_separation"), std::string::npos) << m;
  m = error({"transfer.type=table", "transfer.table_values=[0, 10, 5]",
             "transfer.table_colors=[0, 1, 1]", "transfer.table_opacities=[0, 1, 1]"});
  EXPECT_NE(m.find("values must increase"), std::string::npos) << m;
  m = ErrorOf([] { StageConfig({"camera.width=0"}); });
  EXPECT_NE(m.find("camera.width must be an integer in [1, 16384], got 0"), std::string::npos) << m;
  m = ErrorOf([] { StageConfig({"camera.fov_y=180"}); });
  EXPECT_NE(m.find("camera.fov_y must be a number in (0, 180)"), std::string::npos) << m;
}

TEST(RenderConfig, stereo_angle_sets_the_eye_separation) {
  const Config c = StageConfig({"camera.stereo_angle=6"});
  const RenderSetup s = CreateRenderSetup(c, {256, 256, 256});
  EXPECT_NEAR(s.rig.params().eye_separation, 2 * 768 * std::tan(Radians(3)), 1e-9);
  EXPECT_NEAR(Degrees(s.rig.StereoAngle()), 6, 1e-12);
}

}  // namespace
}  // namespace stereobs::render

namespace stereobs::render {
namespace {

TEST(RayCaster, the_kernel_is_chosen_once_from_what_the_transfer_function_supports) {
  const auto paper = std::make_shared<PaperTransfer>(0.05f);
  const auto table = std::make_shared<TableTransfer>(
      std::vector<float>{0, 255}, std::vector<float>{0, 1}, std::vector<float>{0, 0.05f});
  RenderSettings s = Settings(CompositeMode::kFrontToBack, 1e-6);
  EXPECT_EQ(RayCaster(s, paper).kernel(), RenderKernel::kPackets);
  EXPECT_EQ(RayCaster(s, table).kernel(), RenderKernel::kGeneric);
  // An opacity-corrected ramp is no longer the ramp.
  EXPECT_EQ(RayCaster(s, std::make_shared<OpacityCorrected>(paper, 0.25, 1.0)).kernel(),
            RenderKernel::kGeneric);
  s.sampling = Sampling::kNearest;
  EXPECT_EQ(RayCaster(s, paper).kernel(), RenderKernel::kRampScalar);
  s.sampling = Sampling::kTrilinear;
  s.simd = false;
  EXPECT_EQ(RayCaster(s, paper).kernel(), RenderKernel::kRampScalar);
  s.simd = true;
  s.mode = CompositeMode::kMaximum;
  EXPECT_EQ(RayCaster(s, paper).kernel(), RenderKernel::kRampScalar);
  EXPECT_EQ(paper->GrayRampOpacity(), 0.05f);
  EXPECT_FALSE(table->GrayRampOpacity().has_value());
}

TEST(RayCaster, a_placed_region_renders_its_window_as_the_whole_volume_does) {
  const object::Volume whole = Noise(64, 2);
  const RigParams p = SmallRig(20);
  for (const StereoMethod method : {StereoMethod::kOffAxis, StereoMethod::kParallelTrim}) {
    RigParams q = p;
    q.method = method;
    if (method == StereoMethod::kParallelTrim)
      q.eye_separation = 4 * 2 * q.focal_distance * std::tan(StereoRig(q).HorizontalFov() / 2) /
                         static_cast<double>(q.width);
    const StereoRig rig(q);
    const RayCaster caster(Settings(CompositeMode::kFrontToBack, 1e-6),
                           std::make_shared<PaperTransfer>(0.05f));
    const PixelWindow window{13, 9, 17, 11};
    const object::VoxelBox box = caster.Footprint(rig, window, {64, 64, 64});
    ASSERT_FALSE(box.empty());
    const auto& g = std::get<Grid3<uint8_t>>(whole);
    Grid3<uint8_t> region(
        Extent3{box.hi[0] - box.lo[0], box.hi[1] - box.lo[1], box.hi[2] - box.lo[2]});
    for (int64_t k = 0; k < region.extent().nz; ++k)
      for (int64_t j = 0; j < region.extent().ny; ++j)
        for (int64_t i = 0; i < region.extent().nx; ++i)
          region(i, j, k) = g(box.lo[0] + i, box.lo[1] + j, box.lo[2] + k);
    region.PlaceIn(box.lo, g.extent());
    EXPECT_TRUE(region.IsRegion());
    const StereoPair part = caster.RenderStereo(Pad(object::Volume(region)), rig, window);
    const StereoPair full = caster.RenderStereo(whole, rig);
    for (const auto& [mine, frame] :
         {std::pair{&part.left, &full.left}, {&part.right, &full.right}}) {
      // The window knows its place in the (trimmed) frame.
      EXPECT_EQ(mine->x0(), 13);
      EXPECT_EQ(mine->y0(), 9);
      EXPECT_EQ(mine->frame_width(), q.width);
      EXPECT_EQ(mine->frame_height(), q.height);
      for (int64_t y = 0; y < window.height; ++y)
        for (int64_t x = 0; x < window.width; ++x)
          ASSERT_EQ((*mine)(x, y), (*frame)(window.x0 + x, window.y0 + y));
    }
  }
}

TEST(RayCaster, pixels_outside_the_windows_reading_a_box_ignore_its_voxels) {
  // The voxels of a box set to 255: every pixel outside WindowsReading's windows renders as
  // before, some inside do not, and the windows are no wider than the changed pixels with the
  // spare voxel's pixels around them. Both stereo methods, each kernel, each sampling.
  const object::Volume noise = Noise(32, 4);
  const object::VoxelBox box{{13, 15, 9}, {18, 19, 14}};
  Grid3<uint8_t> bright = std::get<Grid3<uint8_t>>(noise);
  for (int64_t k = box.lo[2]; k < box.hi[2]; ++k)
    for (int64_t j = box.lo[1]; j < box.hi[1]; ++j)
      for (int64_t i = box.lo[0]; i < box.hi[0]; ++i) bright(i, j, k) = 255;
  for (const StereoMethod method : {StereoMethod::kOffAxis, StereoMethod::kParallelTrim})
    for (const CompositeMode mode : {CompositeMode::kFrontToBack, CompositeMode::kXray})
      for (const Sampling sampling : {Sampling::kTrilinear, Sampling::kNearest})
        for (const bool simd : {true, false}) {
          RigParams q = SmallRig(4);
          q.method = method;
          if (method == StereoMethod::kParallelTrim)
            q.eye_separation = 4 * 2 * q.focal_distance *
                               std::tan(StereoRig(q).HorizontalFov() / 2) /
                               static_cast<double>(q.width);
          const StereoRig rig(q);
          RenderSettings settings = Settings(mode);
          settings.sampling = sampling;
          settings.simd = simd;
          const RayCaster caster(settings, std::make_shared<PaperTransfer>(0.05f));
          const PixelWindow frame{0, 0, q.width, q.height};
          const std::array<PixelWindow, 2> windows =
              caster.WindowsReading(rig, frame, box, {32, 32, 32});
          const StereoPair before = caster.RenderStereo(noise, rig);
          const StereoPair after = caster.RenderStereo(object::Volume(bright), rig);
          const std::array<std::pair<const Image<float>*, const Image<float>*>, 2> eyes{
              std::pair{&before.left, &after.left}, std::pair{&before.right, &after.right}};
          for (size_t e = 0; e < 2; ++e) {
            const PixelWindow& w = windows[e];
            int64_t x0 = q.width, y0 = q.height, x1 = -1, y1 = -1;
            for (int64_t y = 0; y < q.height; ++y)
              for (int64_t x = 0; x < q.width; ++x) {
                const bool inside =
                    x >= w.x0 && x < w.x0 + w.width && y >= w.y0 && y < w.y0 + w.height;
                if ((*eyes[e].first)(x, y) == (*eyes[e].second)(x, y)) continue;
                ASSERT_TRUE(inside) << "eye " << e << " pixel " << x << ", " << y;
                x0 = std::min(x0, x), y0 = std::min(y0, y);
                x1 = std::max(x1, x), y1 = std::max(y1, y);
              }
            ASSERT_GE(x1, x0) << "no pixel changed";
            EXPECT_LE(x0 - w.x0, 3) << e;
            EXPECT_LE(y0 - w.y0, 3) << e;
            EXPECT_LE(w.x0 + w.width - 1 - x1, 3) << e;
            EXPECT_LE(w.y0 + w.height - 1 - y1, 3) << e;
          }
          // A box no ray reaches: nothing to render again.
          const std::array<PixelWindow, 2> none =
              caster.WindowsReading(rig, {0, 0, 4, 4}, box, {32, 32, 32});
          EXPECT_EQ(none[0].width, 0);
          EXPECT_EQ(none[1].width, 0);
        }
}

}  // namespace
}  // namespace stereobs::render
