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
#include "stereobs/observer/observer_config.h"
#include "stereobs/render/volume_sampler.h"
#include "stereobs/stats/planning.h"
#include "stereobs/study/comparisons.h"
#include "stereobs/study/detection.h"
#include "stereobs/study/run.h"
#include "stereobs/study/study_config.h"

namespace stereobs::study {
namespace {

constexpr std::array<object::Hypothesis, 2> kClasses = {object::Hypothesis::kAbsent,
                                                        object::Hypothesis::kPresent};

Eigen::VectorXd Concat(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  Eigen::VectorXd v(a.size() + b.size());
  v << a, b;
  return v;
}

// Enough bands for a few ranks or threads each, few enough that the rows their rays share
// across band edges stay a small part of the volume.
constexpr int64_t kExampleBands = 8;

}  // namespace

int64_t ExampleBands(const Config& config) {
  if (config.GetFloat("imaging.blur_sigma") > 0) return 1;
  return std::clamp<int64_t>(config.GetInt("camera.height"), 1, kExampleBands);
}

void CheckConfig(const Config& config) {
  StudyComparisons comparisons(config);  // the reference point must exist
  for (const SweepPoint& point : config.SweepPoints()) {
    const Config c = config.AtPoint(point);
    // Each task's own checks, as `run` makes them before its first image: the stages, the
    // regions of interest, the split, the signal; the estimation task's settings and counts.
    const Task& task = TaskOf(c);
    task.Plan(c);
    task.Check(c);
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
  // The example pair each point writes at its end: a whole volume, its padded copy, and both
  // eyes' whole frames rendered, displayed and as PNGs (side by side, anaglyph), as `stereobs
  // render` counts them.
  const uint64_t example =
      model_.PeakBytes() + render::WholePairBytes(render_, model_.extent(), model_.voxel_type());
  return static_cast<uint64_t>(std::max(threads, 1)) * per_image + 9 * moments + statistics +
         example;
}

void StudyPipeline::CheckMemory(int threads, uint64_t extra) const {
  RequireMemory(MemoryNeeded(threads) + extra,
                "the study on " + std::to_string(threads) + " threads",
                "lower volume.size, camera.width/height, observer.roi_size, "
                "study.images_per_class or --threads");
}

StudyPipeline::StudyPipeline(const Config& c, const object::ImageData& data)
    : randomness_(ReadRandomness(c)),
      model_(object::CreateObjectModel(c, randomness_, data)),
      render_(render::CreateRenderSetup(c, model_.extent())),
      display_(display::CreateDisplayModel(c, randomness_.seed)),
      observers_(observer::CreateObserverSet(c, randomness_.seed)),
      images_per_class_(c.GetInt("study.images_per_class")),
      region_only_(c.GetBool("study.region_only")),
      full_frames_(c.GetBool("study.full_frames")),
      example_bands_(ExampleBands(c)) {
  c.RequireUnread("estimation", c.GetString("study.task") == "estimation", "study.task",
                  "does not read [estimation]");
  c.RequireUnread("search", c.GetString("study.task") == "search", "study.task",
                  "does not read [search]");
  const object::Signal* signal = model_.signal();
  if (!signal) c.Fail("signal.type", "observers need a signal to detect");
  // Where the signal's centre projects in each eye.
  const auto centre = signal->Centre();
  const Extent3 e = model_.extent();
  const render::RigParams& rig = render_.rig.params();
  observer::EyeRegions eyes;
  try {
    eyes = observer::PlaceEyeRegions(observers_.settings().roi_size, render_.rig,
                                     VoxelToWorld(centre, e));
  } catch (const Error& err) {
    c.Fail("observer.roi_size", err.what());
  }
  roi_ = eyes.roi;
  signal_px_ = eyes.signal_x;
  signal_py_ = eyes.signal_y;
  try {
    split_ = observers_.Split(images_per_class_);
  } catch (const Error& err) {
    c.Fail("study.images_per_class", err.what());
  }

  window_ = eyes.window;
  if (full_frames_) window_ = {0, 0, rig.width, rig.height};
  if (observers_.NeedsVolume()) {
    try {
      cube_ = observer::CubeAround(centre, observers_.settings().volume_roi_size, e);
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

void PasteWindow(const Image<float>& part, Image<float>& into) {
  STEREOBS_CHECK(part.frame_width() == into.frame_width() &&
                 part.frame_height() == into.frame_height());
  const int64_t dx = part.x0() - into.x0(), dy = part.y0() - into.y0();
  STEREOBS_CHECK(dx >= 0 && dy >= 0 && dx + part.width() <= into.width() &&
                 dy + part.height() <= into.height());
  for (int64_t y = 0; y < part.height(); ++y)
    for (int64_t x = 0; x < part.width(); ++x) into(dx + x, dy + y) = part(x, y);
}

observer::ObserverInputs StudyPipeline::Inputs(const object::ImageKey& key,
                                               ClipCounts* clipping) const {
  return InputsOf(model_, key, clipping);
}

observer::ObserverInputs StudyPipeline::InputsOf(const object::ObjectModel& model,
                                                 const object::ImageKey& key) const {
  return InputsOf(model, key, nullptr);
}

observer::ObserverInputs StudyPipeline::InputsOf(const object::ObjectModel& model,
                                                 const object::ImageKey& key,
                                                 ClipCounts* clipping) const {
  // Only the voxels the rays and the volume observer read, unless asked for whole volumes:
  // the same pixels either way (tested).
  return Read(Show(model, key, window_, region_only_ ? &region_ : nullptr, clipping));
}

StudyPipeline::SignalSet StudyPipeline::PrepareSignals(
    std::vector<object::ObjectModel> models) const {
  const Extent3& e = model_.extent();
  // The voxels any of the signals reaches: the rest are the background's in every model.
  object::VoxelBox reach{{e.nx, e.ny, e.nz}, {0, 0, 0}};
  for (const object::ObjectModel& model : models) {
    if (!model.signal()) continue;
    const object::VoxelBox s = model.signal()->Support(e);
    if (s.empty()) continue;
    for (int a = 0; a < 3; ++a) {
      reach.lo[a] = std::min(reach.lo[a], s.lo[a]);
      reach.hi[a] = std::max(reach.hi[a], s.hi[a]);
    }
  }
  SignalSet set;
  set.changed = render_.caster.WindowsReading(render_.rig, window_, reach, e);
  set.models = std::move(models);
  return set;
}

std::vector<observer::ObserverInputs> StudyPipeline::InputsOfSignals(
    const SignalSet& set, const object::ImageKey& key) const {
  const Extent3& e = model_.extent();
  const object::VoxelBox box =
      region_only_ ? region_ : object::VoxelBox{{0, 0, 0}, {e.nx, e.ny, e.nz}};
  // GenerateRegion over the whole volume is Generate: the same voxels as InputsOf's.
  const object::ObjectModel::RegionBackground background = model_.BackgroundOfRegion(key, box);
  const bool changes = set.changed[0].width > 0 || set.changed[1].width > 0;
  std::vector<observer::ObserverInputs> out;
  out.reserve(set.models.size());
  render::StereoPair first;
  for (size_t m = 0; m < set.models.size(); ++m) {
    Shown image;
    image.volume = set.models[m].RegionWithSignal(background);
    auto padded = [&] { return render::Pad(image.volume, render_.caster.settings().simd); };
    if (m == 0) {
      first = render_.caster.RenderStereo(padded(), render_.rig, window_);
      image.shown = display_.Apply(first, key);
    } else {
      // Every pixel outside the changed windows reads the first model's voxels only.
      render::StereoPair rendered = first;
      if (changes) {
        const render::StereoPair part =
            render_.caster.RenderStereoWindows(padded(), render_.rig, set.changed);
        PasteWindow(part.left, rendered.left);
        PasteWindow(part.right, rendered.right);
      }
      image.shown = display_.Apply(rendered, key);
    }
    out.push_back(Read(image));
  }
  return out;
}

observer::ObserverInputs StudyPipeline::Read(const Shown& image) const {
  observer::ObserverInputs in;
  in.left = observer::ExtractRoi(image.shown.left, roi_[0]);
  in.right = observer::ExtractRoi(image.shown.right, roi_[1]);
  if (observers_.NeedsVolume()) in.volume = observer::ExtractCube(image.volume, cube_);
  return in;
}

StudyPipeline::Shown StudyPipeline::Show(const object::ObjectModel& model,
                                         const object::ImageKey& key,
                                         const render::PixelWindow& window,
                                         const object::VoxelBox* region,
                                         ClipCounts* clipping) const {
  object::ObjectModel::Clipping* voxels = clipping ? &clipping->voxels : nullptr;
  Shown image;
  image.volume =
      region ? model.GenerateRegion(key, *region, voxels) : model.Generate(key, nullptr, voxels);
  image.shown = ShowVolume(image.volume, key, window, clipping);
  return image;
}

render::StereoPair StudyPipeline::ShowVolume(const object::Volume& volume,
                                             const object::ImageKey& key,
                                             const render::PixelWindow& window,
                                             ClipCounts* clipping) const {
  const render::StereoPair rendered = render_.caster.RenderStereo(
      render::Pad(volume, render_.caster.settings().simd), render_.rig, window);
  render::StereoPair shown =
      display_.Apply(rendered, key, clipping ? &clipping->clamped_pixels : nullptr);
  if (clipping) clipping->shown_pixels += shown.left.size() + shown.right.size();
  return shown;
}

ExamplePair StudyPipeline::Example(const object::ImageKey& key) const {
  return ExampleOf(model_, key);
}

ExamplePair StudyPipeline::ExampleOf(const object::ObjectModel& model,
                                     const object::ImageKey& key) const {
  return ExampleFrom(render_.caster.RenderStereo(model.Generate(key), render_.rig), key);
}

render::StereoPair StudyPipeline::ExampleBand(const object::ObjectModel& model,
                                              const object::ImageKey& key, int64_t band) const {
  if (example_bands_ == 1) return render_.caster.RenderStereo(model.Generate(key), render_.rig);
  const render::PixelWindow window = ExampleBandWindow(band);
  object::VoxelBox box = render_.caster.Footprint(render_.rig, window, model.extent());
  // No ray of the band meets the volume: it reads none of the voxels, so any one will do.
  if (box.empty()) box = {{0, 0, 0}, {1, 1, 1}};
  return render_.caster.RenderStereo(
      render::Pad(model.GenerateRegion(key, box), render_.caster.settings().simd), render_.rig,
      window);
}

render::PixelWindow StudyPipeline::ExampleBandWindow(int64_t band) const {
  STEREOBS_CHECK(band >= 0 && band < example_bands_);
  const render::RigParams& rig = render_.rig.params();
  const int64_t y0 = band * rig.height / example_bands_,
                y1 = (band + 1) * rig.height / example_bands_;
  return {0, y0, rig.width, y1 - y0};
}

render::StereoPair StudyPipeline::ExampleFrame() const {
  const render::RigParams& rig = render_.rig.params();
  return {Image<float>(rig.width, rig.height), Image<float>(rig.width, rig.height)};
}

ExamplePair StudyPipeline::ExampleFrom(const render::StereoPair& rendered,
                                       const object::ImageKey& key) const {
  ExamplePair e;
  e.shown = display_.Apply(rendered, key);
  e.units = display_.Units();
  const io::PngScale range = display_.PngScaleOf(e.shown);
  e.png_scale = range.scale;
  e.png_offset = range.offset;
  return e;
}

void TrainingPartial::Merge(const TrainingPartial& p) {
  moments.Merge(p.moments);
  left_absent.Merge(p.left_absent);
  stereo_absent.Merge(p.stereo_absent);
  stereo_present_sum += p.stereo_present_sum;
  volume_absent.Merge(p.volume_absent);
  clipping.voxels.clipped += p.clipping.voxels.clipped;
  clipping.voxels.voxels += p.clipping.voxels.voxels;
  clipping.clamped_pixels += p.clipping.clamped_pixels;
  clipping.shown_pixels += p.clipping.shown_pixels;
  groups += p.groups;
}

void TrainingPartial::Write(ByteWriter& w) const {
  w.Put<int64_t>(groups);
  moments.Write(w);
  left_absent.Write(w);
  stereo_absent.Write(w);
  volume_absent.Write(w);
  w.PutVector(stereo_present_sum);
  w.Put<int64_t>(clipping.voxels.clipped);
  w.Put<int64_t>(clipping.voxels.voxels);
  w.Put<int64_t>(clipping.clamped_pixels);
  w.Put<int64_t>(clipping.shown_pixels);
}

void TrainingPartial::Read(ByteReader& r) {
  groups = r.Get<int64_t>();
  moments.Read(r);
  left_absent.Read(r);
  stereo_absent.Read(r);
  volume_absent.Read(r);
  if (!r.GetVectorInto(stereo_present_sum)) r.Fail("a mean signal of another size");
  clipping.voxels.clipped = r.Get<int64_t>();
  clipping.voxels.voxels = r.Get<int64_t>();
  clipping.clamped_pixels = r.Get<int64_t>();
  clipping.shown_pixels = r.Get<int64_t>();
  if (groups < 0) r.Fail("a negative number of groups");
}

int64_t StudyPipeline::TrainingGroups() const {
  return (split_.train + observer::kTrainingGroup - 1) / observer::kTrainingGroup;
}

int64_t StudyPipeline::GroupImages(int64_t begin, int64_t end) const {
  return 2 * (std::min(split_.train, end * observer::kTrainingGroup) -
              std::min(split_.train, begin * observer::kTrainingGroup));
}

TrainingPartial StudyPipeline::NewPartial() const {
  const Eigen::Index roi_pixels = roi_[0].size * roi_[0].size;
  return TrainingPartial{observer::TrainingMoments(observers_),
                         stats::ClassMoments(roi_pixels),
                         stats::ClassMoments(2 * roi_pixels),
                         stats::ClassMoments(cube_.size * cube_.size * cube_.size),
                         Eigen::VectorXd::Zero(2 * roi_pixels),
                         {},
                         0};
}

std::vector<TrainingPartial> StudyPipeline::TrainGroups(int64_t begin, int64_t end,
                                                        ProgressReporter* progress,
                                                        const std::atomic<bool>* stop) const {
  std::vector<int64_t> groups;
  for (int64_t g = begin; g < end; ++g) groups.push_back(g);
  return TrainGroups(groups, progress, stop);
}

std::vector<TrainingPartial> StudyPipeline::TrainGroups(const std::vector<int64_t>& groups,
                                                        ProgressReporter* progress,
                                                        const std::atomic<bool>* stop) const {
  auto stopped = [&] { return stop && stop->load(); };
  constexpr int64_t kGroup = observer::kTrainingGroup;
  std::vector<TrainingPartial> batch;
  for (size_t g = 0; g < groups.size(); ++g) batch.push_back(NewPartial());
  ParallelFor(0, static_cast<int64_t>(groups.size()), [&](int64_t b) {
    TrainingPartial& p = batch[static_cast<size_t>(b)];
    const int64_t group = groups[static_cast<size_t>(b)];
    STEREOBS_CHECK(group >= 0 && group < TrainingGroups());
    const int64_t first = group * kGroup, last = std::min(split_.train, first + kGroup);
    for (int64_t i = first; i < last && !stopped(); ++i) {
      for (object::Hypothesis h : kClasses) {
        const bool absent = h == object::Hypothesis::kAbsent;
        const observer::ObserverInputs in =
            Inputs({h, static_cast<uint32_t>(i)}, absent ? &p.clipping : nullptr);
        p.moments.Add(h, in);
        if (absent) {
          p.left_absent.Add(in.left);
          p.stereo_absent.Add(Concat(in.left, in.right));
          if (observers_.NeedsVolume()) p.volume_absent.Add(in.volume);
        } else {
          p.stereo_present_sum += Concat(in.left, in.right);
        }
        if (progress) progress->Add(1);
      }
    }
    p.groups = 1;
  });
  if (stopped()) batch.clear();
  return batch;
}

observer::TrainedObservers StudyPipeline::Train(const TrainingPartial& training) const {
  STEREOBS_CHECK_EQ(training.groups, TrainingGroups());
  return observer::TrainedObservers(observers_, training.moments);
}

observer::Statistics StudyPipeline::NewStatistics() const {
  const size_t n_test = static_cast<size_t>(split_.test);
  return observer::Statistics(observers_.size(),
                              {std::vector<double>(n_test), std::vector<double>(n_test)});
}

std::vector<double> StudyPipeline::TestImage(const observer::TrainedObservers& trained,
                                             int64_t t) const {
  std::vector<double> row(2 * observers_.size());
  for (object::Hypothesis h : kClasses) {
    const object::ImageKey key{h, static_cast<uint32_t>(split_.first_test + t)};
    const observer::ObserverInputs in = Inputs(key);
    for (size_t o = 0; o < observers_.size(); ++o)
      row[2 * o + static_cast<size_t>(h)] = trained.Statistic(o, in, key);
  }
  return row;
}

bool StudyPipeline::Test(const observer::TrainedObservers& trained, int64_t begin, int64_t end,
                         observer::Statistics& statistics, ProgressReporter* progress,
                         const std::atomic<bool>* stop) const {
  auto stopped = [&] { return stop && stop->load(); };
  ParallelFor(begin, end, [&](int64_t t) {
    if (stopped()) return;
    const std::vector<double> row = TestImage(trained, t);
    for (size_t o = 0; o < observers_.size(); ++o)
      for (size_t h = 0; h < 2; ++h) statistics[o][h][static_cast<size_t>(t)] = row[2 * o + h];
    if (progress) progress->Add(2);
  });
  return !stopped();
}

std::vector<std::string> StudyPipeline::BackgroundDraws() const {
  std::vector<std::string> draws;
  const object::Background& background = model_.background();
  if (background.DrawOf({object::Hypothesis::kAbsent, 0}).empty()) return draws;
  for (object::Hypothesis h : kClasses)
    for (int64_t i = 0; i < images_per_class_; ++i) {
      const object::ImageKey key{h, static_cast<uint32_t>(i)};
      draws.push_back(std::string(object::HypothesisName(h)) + "," + std::to_string(i) + ",\"" +
                      background.DrawOf(key) + "\"");
    }
  return draws;
}

StudyResult StudyPipeline::Finish(const TrainingPartial& total,
                                  const observer::TrainedObservers& trained,
                                  observer::Statistics statistics,
                                  std::vector<std::string> background_draws) const {
  StudyResult result;
  result.roi = roi_;
  result.signal_pixel_x = signal_px_;
  result.signal_pixel_y = signal_py_;
  result.images = ImagesPerRun();
  result.first_test = split_.first_test;
  result.observers = trained.Results(std::move(statistics));
  // How far training error holds the held-out figures below the ideal ones (none with
  // resubstitution: there are no held-out images).
  if (!observers_.settings().resubstitution) {
    const observer::ObserverSettings& settings = observers_.settings();
    observer::SetTrainingDiagnostics(result.observers, [&settings](int64_t train) {
      return stats::SmallestCount(2, int64_t{1} << 40, [&](int64_t n) {
        const observer::ImageSplit k = observer::SplitCounts(settings, n);
        return k.train >= train && k.test >= 2;
      });
    });
  }
  result.background_draws = std::move(background_draws);

  Diagnostics& d = result.diagnostics;
  d.pixel_mean = total.left_absent.mean().mean();
  d.left_covariance = total.left_absent.Covariance();
  d.pixel_variance = d.left_covariance.diagonal().mean();
  d.stereo_covariance = total.stereo_absent.Covariance();
  d.mean_signal =
      total.stereo_present_sum /
          static_cast<double>(total.moments.Of(0, object::Hypothesis::kPresent).count()) -
      total.stereo_absent.mean();
  d.clipped_voxels = total.clipping.voxels.clipped;
  d.counted_voxels = total.clipping.voxels.voxels;
  d.clamped_pixels = total.clipping.clamped_pixels;
  d.shown_pixels = total.clipping.shown_pixels;
  if (observers_.NeedsVolume()) {
    d.volume_mean = total.volume_absent.mean().mean();
    d.volume_variance = total.volume_absent.Covariance().diagonal().mean();
  }
  return result;
}

StudyResult StudyPipeline::Run(ProgressReporter* progress, const std::atomic<bool>* stop) const {
  // The rounds of a run on one process (study/run.h), as the study loop runs the detection
  // task: neither the training fold nor the test statistics depend on the thread count.
  LocalCommunicator local;
  const DetectionPoint task(*this);
  std::unique_ptr<TaskPartial> state = task.NewPartial();
  if (!AdvancePoint(task, local, *state, {progress, stop, {}, 0})) {
    StudyResult r;
    r.complete = false;
    return r;
  }
  return task.Result(*state);
}

}  // namespace stereobs::study
