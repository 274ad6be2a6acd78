// The study pipeline: every image is generated, rendered (only the pixels the observers read),
// passed through the display, reduced to each observer's inputs, and dropped. Training images
// come first and accumulate mergeable moments; the templates are then fixed and the test images
// give the test statistics. Memory stays bounded whatever the number of images, and the results
// are the same bits for any thread count.
//
//   StudyPipeline pipeline(config);
//   StudyResult result = pipeline.Run(&progress);
#pragma once

#include <Eigen/Dense>
#include <array>
#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "stereobs/core/bytes.h"
#include "stereobs/core/config.h"
#include "stereobs/core/progress.h"
#include "stereobs/display/display_model.h"
#include "stereobs/object/object_config.h"
#include "stereobs/object/object_model.h"
#include "stereobs/observer/observer_set.h"
#include "stereobs/observer/roi.h"
#include "stereobs/observer/training.h"
#include "stereobs/render/render_config.h"
#include "stereobs/stats/comparison.h"
#include "stereobs/stats/moments.h"
#include "stereobs/stats/snr.h"

namespace stereobs::study {

using observer::ObserverResult;

// The paper's Fig. 3 and Fig. 4: the data before and after S_g, over the signal-absent
// training images.
struct Diagnostics {
  double volume_mean = 0, volume_variance = 0;  // voxels of the cube around the signal
  double pixel_mean = 0, pixel_variance = 0;    // left-eye ROI pixels (after S_v)
  Eigen::MatrixXd left_covariance;              // of the left ROI pixels, g_l (or L_l)
  Eigen::MatrixXd stereo_covariance;  // of both ROIs (L_g): its off-diagonal blocks are the
                                      // left-right cross-covariance
  // The mean signal through the whole chain: the mean of both ROIs (left, then right, each row
  // by row) over the signal-present training images minus that over the signal-absent ones.
  Eigen::VectorXd mean_signal;
  // Voxels of the signal-absent training images' volumes (the regions the observers read, or
  // whole volumes) whose values fell outside [0, 255] and were clipped to 8-bit gray levels.
  int64_t clipped_voxels = 0, counted_voxels = 0;
  // Pixels of the same images' displayed windows (both eyes) whose luminance a display profile
  // made negative, clamped to 0 cd/m^2, of all the pixels shown.
  int64_t clamped_pixels = 0, shown_pixels = 0;
};

struct StudyResult {
  std::vector<ObserverResult> observers;
  Diagnostics diagnostics;
  int64_t images = 0;
  bool complete = true;                // false when stopped early
  std::array<observer::Roi, 2> roi{};  // [left, right]
  std::array<double, 2> signal_pixel_x{}, signal_pixel_y{};
  // What each image drew beyond its random voxels (a collection's volume, sub-volume and
  // flips): "class,index,draw" lines for every image of both classes; empty when nothing.
  std::vector<std::string> background_draws;
  // The image index of each class's first test image (test images are consecutive).
  int64_t first_test = 0;
};

// What the chain clipped in some images: voxels to gray levels, and negative luminance to 0.
struct ClipCounts {
  object::ObjectModel::Clipping voxels;
  int64_t clamped_pixels = 0, shown_pixels = 0;
};

// The training images' moments over consecutive training groups (observer::kTrainingGroup
// images of each class each), or their fold from group 0: what the observers are trained on,
// and the diagnostics. Folding groups one after another in index order gives the same bits
// wherever each group was computed.
struct TrainingPartial {
  observer::TrainingMoments moments;
  stats::ClassMoments left_absent, stereo_absent, volume_absent;
  Eigen::VectorXd stereo_present_sum;
  ClipCounts clipping;  // of the signal-absent images
  int64_t groups = 0;   // how many groups these moments hold

  // `other`'s groups after these.
  void Merge(const TrainingPartial& other);
  // Exactly these moments as bytes, and back (an Error when they do not fit the pipeline).
  void Write(ByteWriter& w) const;
  void Read(ByteReader& r);
};

// One full stereo pair as the observers' display shows it, for the report.
struct ExamplePair {
  render::StereoPair shown;
  // How the example's PNGs map values to gray: as they are (gray level fractions), or the
  // pair's own luminance range onto [0, 255].
  float png_scale = 1, png_offset = 0;
  std::string units;  // of `shown`: see DisplayModel::Units
};

// The example pair is rendered in bands of rows, each from the voxels its rays read, so that
// the ranks and threads of a run share it: this many bands (one under an imaging blur, where a
// region costs a whole volume).
int64_t ExampleBands(const Config& config);

// The pixels of `part` (a window of the same frame) into `into`.
void PasteWindow(const Image<float>& part, Image<float>& into);

// The checks every command makes of a configuration: for every sweep point, everything `run`
// checks before its first image but the memory (which depends on the machine and the threads):
// each stage (object, renderer, display, observers), the regions of interest, the train/test
// split and the signal (detection), the estimation settings and image counts (estimation);
// and the comparisons' reference point. A value that does not fit with the rest is an Error
// here, whichever command reads it.
void CheckConfig(const Config& config);

class StudyPipeline {
 public:
  // With data.read false, no volume is read (study/task.h ImageData): the pipeline finishes a
  // point from its partial, and makes no image.
  explicit StudyPipeline(const Config& config, const object::ImageData& data = {});

  // With `stop`, returns early (complete = false) once it is set.
  StudyResult Run(ProgressReporter* progress = nullptr,
                  const std::atomic<bool>* stop = nullptr) const;

  // Run in pieces, for runs split over processes, shards and resumed runs (study/run.h):
  // training groups, then the templates from their fold, then test images, then the result.
  // Any piece may run anywhere; the result is the same bits.
  int64_t TrainingGroups() const;
  // The images of both classes in training groups [begin, end).
  int64_t GroupImages(int64_t begin, int64_t end) const;
  TrainingPartial NewPartial() const;
  // Groups [begin, end), each its own partial, in parallel. Once `stop` is set it returns
  // nothing (a group half done is no group).
  std::vector<TrainingPartial> TrainGroups(int64_t begin, int64_t end, ProgressReporter* progress,
                                           const std::atomic<bool>* stop) const;
  // The same for any list of groups, in its order.
  std::vector<TrainingPartial> TrainGroups(const std::vector<int64_t>& groups,
                                           ProgressReporter* progress,
                                           const std::atomic<bool>* stop) const;
  // The templates, from the fold of every training group.
  observer::TrainedObservers Train(const TrainingPartial& training) const;
  // Test images [begin, end) of both classes into statistics[o][h][begin .. end), in parallel;
  // false when `stop` ended it early (the slots are then partly written).
  bool Test(const observer::TrainedObservers& trained, int64_t begin, int64_t end,
            observer::Statistics& statistics, ProgressReporter* progress,
            const std::atomic<bool>* stop) const;
  // Test image t of both classes: each observer's statistics, [observer][class] in a row.
  std::vector<double> TestImage(const observer::TrainedObservers& trained, int64_t t) const;
  // Statistics [observer][class][test image], zero, for every test image.
  observer::Statistics NewStatistics() const;
  // What each image drew beyond its random voxels (StudyResult::background_draws); reads the
  // collection's volumes.
  std::vector<std::string> BackgroundDraws() const;
  // The point's result from the fold of every training group, every test statistic and the
  // images' draws.
  StudyResult Finish(const TrainingPartial& training, const observer::TrainedObservers& trained,
                     observer::Statistics statistics,
                     std::vector<std::string> background_draws) const;
  // The inputs of one image, for tests.
  observer::ObserverInputs Inputs(const object::ImageKey& key,
                                  ClipCounts* clipping = nullptr) const;
  // The inputs of image `key` of `model` (model().WithSignal(...): another signal in the same
  // backgrounds), read where this pipeline's observers read.
  observer::ObserverInputs InputsOf(const object::ObjectModel& model,
                                    const object::ImageKey& key) const;
  // Models that differ from model() in their signals only (model().WithSignal(...)), made
  // ready for InputsOfSignals: per eye, the pixels whose rays may read a voxel that one of
  // their signals reaches.
  struct SignalSet {
    std::vector<object::ObjectModel> models;
    std::array<render::PixelWindow, 2> changed;
  };
  SignalSet PrepareSignals(std::vector<object::ObjectModel> models) const;
  // InputsOf(models[m], key) of each model of the set, bit for bit: the background is drawn
  // once for all of them, and after the first model only the changed pixels are rendered.
  std::vector<observer::ObserverInputs> InputsOfSignals(const SignalSet& set,
                                                        const object::ImageKey& key) const;
  // The whole displayed frame of one image (of `model`: another signal in the same
  // backgrounds).
  ExamplePair Example(const object::ImageKey& key) const;
  ExamplePair ExampleOf(const object::ObjectModel& model, const object::ImageKey& key) const;
  // The same in bands: band `band` of example_bands() as rendered (rows of both eyes, placed
  // in their frames), then the displayed pair from the whole rendered frame. The bands pasted
  // into one frame give ExampleFrom the pixels ExampleOf renders, bit for bit.
  int64_t example_bands() const { return example_bands_; }
  render::PixelWindow ExampleBandWindow(int64_t band) const;
  render::StereoPair ExampleBand(const object::ObjectModel& model, const object::ImageKey& key,
                                 int64_t band) const;
  ExamplePair ExampleFrom(const render::StereoPair& rendered, const object::ImageKey& key) const;
  // An empty frame of both eyes, for the bands.
  render::StereoPair ExampleFrame() const;

  // One image of `model` through the chain: the voxels of `region` (the whole volume when null),
  // rendered in both eyes over `window`, then displayed. What InputsOf reads its regions of
  // interest from, and what the search task reads at each candidate location.
  struct Shown {
    object::Volume volume;
    render::StereoPair shown;
  };
  Shown Show(const object::ObjectModel& model, const object::ImageKey& key,
             const render::PixelWindow& window, const object::VoxelBox* region,
             ClipCounts* clipping) const;

  // The memory a run on `threads` threads needs at once (volumes or their regions, padded
  // render copies, frames, moments, test statistics), checked against what this process may
  // use (AvailableMemoryBytes): an Error naming the keys, the bytes needed and available.
  uint64_t MemoryNeeded(int threads) const;
  // `extra`: what the caller holds beside the pipeline (the comparisons' resamples).
  void CheckMemory(int threads, uint64_t extra = 0) const;

  int64_t images_per_class() const { return images_per_class_; }
  // The images Run processes: both classes' training and test images (the same images twice
  // with observer.resubstitution).
  int64_t ImagesPerRun() const { return 2 * (split_.train + split_.test); }
  const observer::ImageSplit& split() const { return split_; }
  const object::ObjectModel& model() const { return model_; }
  const render::RenderSetup& render() const { return render_; }
  const observer::ObserverSet& observers() const { return observers_; }
  const display::DisplayModel& display() const { return display_; }
  const std::array<observer::Roi, 2>& roi() const { return roi_; }
  // study.full_frames: whole frames from whole volumes.
  bool full_frames() const { return full_frames_; }

 private:
  observer::ObserverInputs InputsOf(const object::ObjectModel& model, const object::ImageKey& key,
                                    ClipCounts* clipping) const;
  // The rendered, displayed image of `volume` over `window`, and its regions of interest.
  render::StereoPair ShowVolume(const object::Volume& volume, const object::ImageKey& key,
                                const render::PixelWindow& window, ClipCounts* clipping) const;
  observer::ObserverInputs Read(const Shown& image) const;

  object::Randomness randomness_;
  object::ObjectModel model_;
  render::RenderSetup render_;
  display::DisplayModel display_;
  observer::ObserverSet observers_;
  int64_t images_per_class_;
  observer::ImageSplit split_;
  std::array<observer::Roi, 2> roi_;
  render::PixelWindow window_;  // covers both ROIs, in both eyes (or the whole frame)
  observer::VoxelCube cube_;
  bool region_only_;
  bool full_frames_;  // whole frames from whole volumes
  int64_t example_bands_;
  object::VoxelBox region_;  // the voxels the observers' rays and cube read
  std::array<double, 2> signal_px_{}, signal_py_{};
};

}  // namespace stereobs::study
