// The observers of a study and the inputs each one reads.
//
// A view names the input: "stereo" (both eyes' regions of interest, L_l (+) L_r, eq 8), "left",
// "right", or "volume" (the raw voxels around the signal, before S_g: the information before
// visualization). Names are "kind:view", for example "hotelling:stereo" or "npwe:left". Each
// observer is a linear map of its input to features and a rule that makes a template from the
// features' training moments (docs/observers.md):
//   hotelling  the pixels or voxels themselves;             template K^-1 ds (eq 9)
//   cho        2D channel outputs U^T roi of each eye, or 3D Laguerre-Gauss channels on the
//              volume;                                     template K^-1 ds
//   npw        the pixels or voxels;                       template ds (non-prewhitening)
//   npwe       the pixels;                                 template E^T E ds, E the eye filter
//   bcho       binocular channel pairs at a set of disparities, on the stereo pair; K^-1 ds
//   mscho_a/b  2D channels on each depth slice of the volume; a 2D CHO per slice (a: each
//              slice its own template, b: the central slice's for all), then a Hotelling
//              observer on the slice statistics (Platisa et al. 2011)
//   mscho_c    the same channels, one Hotelling observer on all slices' outputs
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <string>
#include <vector>

namespace stereobs::observer {

enum class View { kStereo, kLeft, kRight, kVolume };
enum class Kind { kHotelling, kCho, kNpw, kNpwe, kBinocularCho, kMsChoA, kMsChoB, kMsChoC };
// How the template comes from the features' moments.
enum class Rule {
  kHotelling,  // K^-1 ds
  kMatched,    // ds, or E^T E ds for NPWE
  kTwoStage,   // slice templates, then a Hotelling observer on the slice statistics
};

struct ObserverSpec {
  std::string name;
  Kind kind = Kind::kHotelling;
  View view = View::kStereo;
};

// The valid names, for the configuration schema.
std::vector<std::string> ObserverNames();
ObserverSpec ParseObserver(const std::string& name);
std::string ViewName(View view);
std::string KindName(Kind kind);
Rule RuleOf(Kind kind);
// Channelized kinds and NPWE take observer.internal_noise.
bool HasInternalNoise(Kind kind);

struct ObserverInputs {
  Eigen::VectorXd left, right;  // ROI pixels, row by row
  Eigen::VectorXd volume;       // voxels of the cube around the signal, x fastest, z slowest
};

// How the observers are trained and tested ([observer] keys other than the list and channels).
struct ObserverSettings {
  int64_t roi_size = 16;        // pixels, each eye's square region of interest
  int64_t volume_roi_size = 6;  // voxels, the volume observer's cube
  double train_fraction = 0.5;  // of each class's images, for training
  bool resubstitution = false;  // test on the training images themselves
  double confidence = 0.95;     // of the intervals
  double internal_noise = 0;    // CHO and NPWE: added variance, a fraction of each input's
};

// The linear maps the observers' features come from; each column is one channel's profile over
// its input (row by row, x fastest). Only those the listed observers use need be given.
struct FeatureMaps {
  Eigen::MatrixXd channels;  // roi^2 x J: the CHO's channels in each eye
  // roi^2 x (J D): the binocular CHO's left and right channels, disparity by disparity.
  Eigen::MatrixXd binocular_left, binocular_right;
  Eigen::MatrixXd volume_channels;  // cube^3 x J3: cho:volume
  Eigen::MatrixXd slice_channels;   // cube^2 x Js: the msCHO's channels on each depth slice
  // roi^2 x roi^2, symmetric: NPWE's eye filter E as a circular convolution of the ROI.
  Eigen::MatrixXd eye_filter;
};

// Which images of each class train and which test: images 0 .. train - 1 train, images
// first_test .. first_test + test - 1 test.
struct ImageSplit {
  int64_t train = 0, first_test = 0, test = 0;
};

// The split of images_per_class images per class alone, without the checks Split makes (for
// planning counts that may not be valid yet).
ImageSplit SplitCounts(const ObserverSettings& settings, int64_t images_per_class);

class ObserverSet {
 public:
  // `seed`: of the internal noise's streams.
  ObserverSet(std::vector<ObserverSpec> specs, FeatureMaps maps, ObserverSettings settings,
              uint64_t seed);
  // With the CHO's channels alone (roi_size^2 x J; may be empty when no observer needs them).
  ObserverSet(std::vector<ObserverSpec> specs, Eigen::MatrixXd channels, ObserverSettings settings,
              uint64_t seed);

  // The split of images_per_class images per class; an Error when it leaves fewer than 2
  // training or test images per class, or too few training images for an observer's dimension.
  ImageSplit Split(int64_t images_per_class) const;

  size_t size() const { return specs_.size(); }
  const ObserverSpec& spec(size_t o) const { return specs_[o]; }
  Eigen::Index Dimension(size_t o) const;
  // The largest covariance the observer's rule inverts (what the training images must exceed).
  Eigen::Index InvertedDimension(size_t o) const;
  Eigen::VectorXd Features(size_t o, const ObserverInputs& inputs) const;
  bool NeedsVolume() const;
  const ObserverSettings& settings() const { return settings_; }
  const Eigen::MatrixXd& channels() const { return maps_.channels; }
  const FeatureMaps& maps() const { return maps_; }
  uint64_t seed() const { return seed_; }
  // The msCHO's depth slices and channels per slice.
  int64_t slices() const { return settings_.volume_roi_size; }
  Eigen::Index slice_features() const { return maps_.slice_channels.cols(); }

  // The template w (on observer o's features) as a template on its input, pixels (left then
  // right for the stereo view) or voxels: sum over features of w_j times the feature's profile.
  Eigen::VectorXd InputTemplate(size_t o, const Eigen::VectorXd& w) const;
  // Observer o's channel profiles on its input, one column per channel (left eye's for the
  // binocular CHO, whose right eye's are `maps().binocular_right`); empty for unchannelized ones.
  const Eigen::MatrixXd* ChannelProfiles(size_t o) const;

 private:
  // Observer o's map of one eye's ROI or of the volume; null: the input itself.
  const Eigen::MatrixXd* EyeMap(size_t o, bool right) const;
  const Eigen::MatrixXd* VolumeMap(size_t o) const;

  std::vector<ObserverSpec> specs_;
  FeatureMaps maps_;
  Eigen::MatrixXd slice_block_;  // the volume map of the msCHO: slice channels on every slice
  ObserverSettings settings_;
  uint64_t seed_;
  Eigen::Index roi_pixels_, volume_voxels_;
};

}  // namespace stereobs::observer
