#include "stereobs/study/pipeline.h"

#include <algorithm>
#include <cmath>

#include "stereobs/core/check.h"
#include "stereobs/core/error.h"
#include "stereobs/core/memory.h"
#include "stereobs/core/parallel.h"
#include "stereobs/core/random.h"
#include "stereobs/display/display_config.h"
#include "stereobs/io/stereo_images.h"
#include "stereobs/object/object_config.h"
#include "stereobs/observer/hotelling.h"
#include "stereobs/observer/observer_config.h"
#include "stereobs/render/volume_sampler.h"
#include "stereobs/study/comparisons.h"

namespace stereobs::study {
namespace {

constexpr std::array<object::Hypothesis, 2> kClasses = {object::Hypothesis::kAbsent,
                                                        object::Hypothesis::kPresent};

Eigen::VectorXd Concat(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  Eigen::VectorXd v(a.size() + b.size());
  v << a, b;
  return v;
}

}  // namespace

void CheckConfig(const Config& config) {
  StudyComparisons comparisons(config);  // the reference point must exist
  for (const SweepPoint& point : config.SweepPoints()) {
    const Config c = config.AtPoint(point);
    const object::ObjectModel model = object::CreateObjectModel(c);
    render::CreateRenderSetup(c, model.extent());
    display::CreateDisplayModel(c);
    observer::CreateObserverSet(c);
  }
}

uint64_t StudyPipeline::MemoryNeeded(int threads) const {
  const uint64_t whole = static_cast<uint64_t>(model_.extent().Count());
  Extent3 held = model_.extent();
  if (region_only_)
    held = {region_.hi[0] - region_.lo[0], region_.hi[1] - region_.lo[1],
            region_.hi[2] - region_.lo[2]};
  const uint64_t voxels = static_cast<uint64_t>(held.Count());
  // The generated voxels (with the reference path's double buffer), the padded copy the rays
  // read, and both eyes' rendered and displayed windows.
  const double fraction = static_cast<double>(voxels) / static_cast<double>(whole);
  const uint64_t generated =
      static_cast<uint64_t>(fraction * static_cast<double>(model_.PeakBytes())) + voxels;
  const uint64_t padded =
      render::PaddedBytes(held, model_.voxel_type(), render_.caster.settings().simd);
  const uint64_t frames = 4 * static_cast<uint64_t>(window_.width * window_.height) * 4 * 2;
  const uint64_t per_image = generated + padded + frames;
  // Moments: a mean and a scatter matrix per class and observer, and the diagnostics, for each
  // group of a batch and the total.
  uint64_t moments = 0;
  for (size_t o = 0; o < observers_.size(); ++o) {
    const uint64_t p = static_cast<uint64_t>(observers_.Dimension(o));
    moments += 2 * (p * p + p) * 8;
  }
  const uint64_t roi = static_cast<uint64_t>(roi_[0].size * roi_[0].size);
  const uint64_t cube = static_cast<uint64_t>(cube_.size * cube_.size * cube_.size);
  moments += (roi * roi + 4 * roi * roi + cube * cube) * 8;
  const uint64_t statistics =
      2 * static_cast<uint64_t>(images_per_class_) * observers_.size() * 8 * 2;
  return static_cast<uint64_t>(std::max(threads, 1)) * per_image + 9 * moments + statistics;
}

void StudyPipeline::CheckMemory(int threads, uint64_t extra) const {
  RequireMemory(MemoryNeeded(threads) + extra,
                "the study on " + std::to_string(threads) + " threads",
                "lower volume.size, camera.width/height, observer.roi_size, "
                "study.images_per_class or --threads");
}

StudyPipeline::StudyPipeline(const Config& c)
    : model_(object::CreateObjectModel(c)),
      render_(render::CreateRenderSetup(c, model_.extent())),
      display_(display::CreateDisplayModel(c)),
      observers_(observer::CreateObserverSet(c)),
      seed_(static_cast<uint64_t>(c.GetInt("study.seed"))),
      images_per_class_(c.GetInt("study.images_per_class")),
      resubstitution_(c.GetBool("observer.resubstitution")),
      confidence_(c.GetFloat("observer.confidence")),
      internal_noise_(c.GetFloat("observer.internal_noise")),
      region_only_(c.GetBool("study.region_only")),
      full_frames_(c.GetBool("study.full_frames")) {
  const object::Signal* signal = model_.signal();
  if (!signal) c.Fail("signal.type", "observers need a signal to detect");
  train_per_class_ = resubstitution_
                         ? images_per_class_
                         : static_cast<int64_t>(std::floor(c.GetFloat("observer.train_fraction") *
                                                           static_cast<double>(images_per_class_)));
  const int64_t test_per_class =
      resubstitution_ ? images_per_class_ : images_per_class_ - train_per_class_;
  if (test_per_class < 2 || train_per_class_ < 2)
    c.Fail("study.images_per_class", "leaves fewer than 2 training or test images per class");
  // Where the signal's centre projects in each eye.
  const auto centre = signal->Centre();
  const Extent3 e = model_.extent();
  const Vec3 world{centre[0] + 0.5 - static_cast<double>(e.nx) / 2,
                   centre[1] + 0.5 - static_cast<double>(e.ny) / 2,
                   centre[2] + 0.5 - static_cast<double>(e.nz) / 2};
  const render::RigParams& rig = render_.rig.params();
  const int64_t size = c.GetInt("observer.roi_size");
  const char* names[2] = {"left", "right"};
  for (int eye = 0; eye < 2; ++eye) {
    const auto p =
        render_.rig.OffAxisEye(eye == 0 ? render::Eye::kLeft : render::Eye::kRight).Project(world);
    signal_px_[eye] = p[0];
    signal_py_[eye] = p[1];
    try {
      roi_[eye] = observer::RoiAround(p[0], p[1], size, rig.width, rig.height, names[eye]);
    } catch (const Error& err) {
      c.Fail("observer.roi_size", err.what());
    }
  }
  for (size_t o = 0; o < observers_.size(); ++o) {
    const int64_t needed = stats::MinimumTrainingImages(observers_.Dimension(o));
    if (2 * train_per_class_ < needed)
      c.Fail("study.images_per_class",
             "observer '" + observers_.spec(o).name + "' has " +
                 std::to_string(observers_.Dimension(o)) + " dimensions and needs at least " +
                 std::to_string(needed) + " training images (" + std::to_string(needed / 2) +
                 " per class), it would have " + std::to_string(2 * train_per_class_) +
                 "; raise study.images_per_class to at least " +
                 std::to_string(static_cast<int64_t>(
                     std::ceil(static_cast<double>(needed / 2) /
                               (resubstitution_ ? 1.0 : c.GetFloat("observer.train_fraction"))))) +
                 " or shrink observer.roi_size");
  }

  // One window holding both ROIs (crosstalk brings each eye's pixels at the other's ROI), a row
  // larger above and below for the passive display's neighbouring rows.
  const int64_t x0 = std::min(roi_[0].x0, roi_[1].x0),
                y0 = std::max<int64_t>(0, std::min(roi_[0].y0, roi_[1].y0) - 1);
  const int64_t x1 = std::max(roi_[0].x0, roi_[1].x0) + size;
  const int64_t y1 = std::min<int64_t>(rig.height, std::max(roi_[0].y0, roi_[1].y0) + size + 1);
  window_ = {x0, y0, x1 - x0, y1 - y0};
  if (full_frames_) window_ = {0, 0, rig.width, rig.height};
  if (observers_.NeedsVolume()) {
    try {
      cube_ = observer::CubeAround(centre, c.GetInt("observer.volume_roi_size"), e);
    } catch (const Error& err) {
      c.Fail("observer.volume_roi_size", err.what());
    }
  }
  region_ = render_.caster.Footprint(render_.rig, window_, e);
  if (observers_.NeedsVolume()) {
    const std::array<int64_t, 3> c0{cube_.i0, cube_.j0, cube_.k0};
    for (int a = 0; a < 3; ++a) {
      region_.lo[a] = std::min(region_.lo[a], c0[a]);
      region_.hi[a] = std::max(region_.hi[a], c0[a] + cube_.size);
    }
  }
  if (region_.empty()) region_only_ = false;  // no ray meets the volume: nothing to save
  if (full_frames_) region_only_ = false;
}

observer::ObserverInputs StudyPipeline::Inputs(const object::ImageKey& key) const {
  // Only the voxels the rays and the volume observer read, unless asked for whole volumes:
  // the same pixels either way (tested).
  const object::Volume volume =
      region_only_ ? model_.GenerateRegion(key, region_) : model_.Generate(key);
  const std::array<int64_t, 3> offset = region_only_ ? region_.lo : std::array<int64_t, 3>{0, 0, 0};
  const render::StereoPair rendered = render_.caster.RenderStereo(
      render::PadRegion(volume, offset, model_.extent(), render_.caster.settings().simd),
      render_.rig, window_);
  const render::StereoPair shown =
      display_.Apply(rendered, key, {window_.x0, window_.y0, render_.rig.params().width});
  observer::ObserverInputs in;
  in.left = observer::ExtractRoi(shown.left, roi_[0], window_.x0, window_.y0);
  in.right = observer::ExtractRoi(shown.right, roi_[1], window_.x0, window_.y0);
  if (observers_.NeedsVolume()) {
    observer::VoxelCube local = cube_;
    local.i0 -= offset[0], local.j0 -= offset[1], local.k0 -= offset[2];
    in.volume = observer::ExtractCube(volume, local);
  }
  return in;
}

ExamplePair StudyPipeline::Example(const object::ImageKey& key) const {
  const render::StereoPair rendered =
      render_.caster.RenderStereo(model_.Generate(key), render_.rig);
  ExamplePair e;
  e.shown = display_.Apply(rendered, key);
  e.units = display_.Units();
  if (display_.params().luminance) {
    const io::PngScale range = io::OwnRange(e.shown.left, e.shown.right);
    e.png_scale = range.scale;
    e.png_offset = range.offset;
  }
  return e;
}

StudyResult StudyPipeline::Run(ProgressReporter* progress, const std::atomic<bool>* stop) const {
  StudyResult result;
  result.roi = roi_;
  result.signal_pixel_x = signal_px_;
  result.signal_pixel_y = signal_py_;
  const size_t n_obs = observers_.size();
  const Eigen::Index roi_pixels = roi_[0].size * roi_[0].size;
  // The moments one group of training images contributes; groups are merged in index order.
  struct Partial {
    std::vector<std::array<stats::ClassMoments, 2>> moments;
    stats::ClassMoments left_absent, stereo_absent, volume_absent;
    Eigen::VectorXd stereo_present_sum;
  };
  auto make_partial = [&] {
    Partial p;
    for (size_t o = 0; o < n_obs; ++o)
      p.moments.push_back({stats::ClassMoments(observers_.Dimension(o)),
                           stats::ClassMoments(observers_.Dimension(o))});
    p.left_absent = stats::ClassMoments(roi_pixels);
    p.stereo_absent = stats::ClassMoments(2 * roi_pixels);
    p.stereo_present_sum = Eigen::VectorXd::Zero(2 * roi_pixels);
    p.volume_absent = stats::ClassMoments(cube_.size * cube_.size * cube_.size);
    return p;
  };
  auto stopped = [&] { return stop && stop->load(); };
  std::atomic<int64_t> images{0};

  // Images go in fixed groups of kGroup indices, kBatch groups at a time in parallel; each
  // group accumulates its own moments and the batch is merged group by group in index order.
  // The grouping does not depend on the thread count, so neither do the results.
  constexpr int64_t kGroup = 16, kBatch = 8;
  Partial total = make_partial();
  const int64_t groups = (train_per_class_ + kGroup - 1) / kGroup;
  for (int64_t first = 0; first < groups; first += kBatch) {
    std::vector<Partial> batch;
    for (int64_t g = first; g < std::min(groups, first + kBatch); ++g)
      batch.push_back(make_partial());
    ParallelFor(0, static_cast<int64_t>(batch.size()), [&](int64_t b) {
      Partial& p = batch[static_cast<size_t>(b)];
      const int64_t begin = (first + b) * kGroup, end = std::min(train_per_class_, begin + kGroup);
      for (int64_t i = begin; i < end && !stopped(); ++i) {
        for (object::Hypothesis h : kClasses) {
          const observer::ObserverInputs in = Inputs({h, static_cast<uint32_t>(i)});
          for (size_t o = 0; o < n_obs; ++o)
            p.moments[o][static_cast<size_t>(h)].Add(observers_.Features(o, in));
          if (h == object::Hypothesis::kAbsent) {
            p.left_absent.Add(in.left);
            p.stereo_absent.Add(Concat(in.left, in.right));
            if (observers_.NeedsVolume()) p.volume_absent.Add(in.volume);
          } else {
            p.stereo_present_sum += Concat(in.left, in.right);
          }
          ++images;
          if (progress) progress->Add(1);
        }
      }
    });
    if (stopped()) return result.images = images, result.complete = false, result;
    for (const Partial& p : batch) {
      for (size_t o = 0; o < n_obs; ++o)
        for (size_t h = 0; h < 2; ++h) total.moments[o][h].Merge(p.moments[o][h]);
      total.left_absent.Merge(p.left_absent);
      total.stereo_absent.Merge(p.stereo_absent);
      total.stereo_present_sum += p.stereo_present_sum;
      total.volume_absent.Merge(p.volume_absent);
    }
  }
  const auto& moments = total.moments;

  std::vector<observer::HotellingTemplate> templates;
  std::vector<double> noise_sd(n_obs, 0.0);
  for (size_t o = 0; o < n_obs; ++o) {
    const bool cho = observers_.spec(o).kind == observer::Kind::kCho;
    const double internal = cho ? internal_noise_ : 0.0;
    templates.push_back(
        observer::TrainHotelling(moments[o][0], moments[o][1], observers_.spec(o).name, internal));
    if (internal > 0) {
      // The internal noise n ~ N(0, internal diag K) seen through the template.
      const Eigen::VectorXd k = stats::PooledCovariance(moments[o][0], moments[o][1]).diagonal();
      noise_sd[o] = std::sqrt(internal * templates[o].w.cwiseAbs2().dot(k));
    }
  }

  // Test images in parallel, each writing its own slot.
  const int64_t first_test = resubstitution_ ? 0 : train_per_class_;
  const int64_t n_test = images_per_class_ - first_test;
  std::vector<std::array<std::vector<double>, 2>> statistics(
      n_obs, {std::vector<double>(static_cast<size_t>(n_test)),
              std::vector<double>(static_cast<size_t>(n_test))});
  ParallelFor(0, n_test, [&](int64_t t) {
    if (stopped()) return;
    for (object::Hypothesis h : kClasses) {
      const object::ImageKey key{h, static_cast<uint32_t>(first_test + t)};
      const observer::ObserverInputs in = Inputs(key);
      const RandomStream noise{seed_, Stream::kInternalNoise, static_cast<uint32_t>(h), key.index};
      for (size_t o = 0; o < n_obs; ++o) {
        double value = templates[o].w.dot(observers_.Features(o, in));
        if (noise_sd[o] > 0) value += noise_sd[o] * noise.NormalAt(o);
        statistics[o][static_cast<size_t>(h)][static_cast<size_t>(t)] = value;
      }
      ++images;
      if (progress) progress->Add(1);
    }
  });
  result.images = images;
  if (stopped()) return result.complete = false, result;

  for (size_t o = 0; o < n_obs; ++o) {
    ObserverResult r;
    r.spec = observers_.spec(o);
    r.dimension = observers_.Dimension(o);
    r.train = {moments[o][0].count(), moments[o][1].count()};
    r.test = {static_cast<int64_t>(statistics[o][0].size()),
              static_cast<int64_t>(statistics[o][1].size())};
    r.snr = stats::EstimateHotellingSnr(templates[o].d2, r.train[0], r.train[1], r.dimension,
                                        confidence_);
    r.auc = stats::EstimateAuc(statistics[o][1], statistics[o][0], confidence_);
    r.statistic_snr = stats::StatisticSnr(statistics[o][1], statistics[o][0]);
    r.auc_from_snr = stats::AucFromSnr(r.statistic_snr);
    r.held_out = stats::HeldOutSnr({&statistics[o][1], &statistics[o][0]}, confidence_);
    r.statistics = std::move(statistics[o]);
    r.covariance = stats::PooledCovariance(moments[o][0], moments[o][1]);
    r.template_w = templates[o].w;
    result.observers.push_back(std::move(r));
  }

  Diagnostics& d = result.diagnostics;
  d.pixel_mean = total.left_absent.mean().mean();
  d.left_covariance = total.left_absent.Covariance();
  d.pixel_variance = d.left_covariance.diagonal().mean();
  d.stereo_covariance = total.stereo_absent.Covariance();
  d.mean_signal = total.stereo_present_sum / static_cast<double>(moments[0][1].count()) -
                  total.stereo_absent.mean();
  if (observers_.NeedsVolume()) {
    d.volume_mean = total.volume_absent.mean().mean();
    d.volume_variance = total.volume_absent.Covariance().diagonal().mean();
  }
  return result;
}

}  // namespace stereobs::study
