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

#include "stereobs/core/config.h"
#include "stereobs/stats/moments.h"

namespace stereobs::observer {

enum class View { kStereo, kLeft, kRight, kVolume };
// How the template comes from the features' moments.
enum class Rule {
  kHotelling,  // K^-1 ds
  kMatched,    // ds, or E^T E ds for NPWE
  kTwoStage,   // slice templates, then a Hotelling observer on the slice statistics
};

class ObserverKind;

struct ObserverSpec {
  std::string name;
  const ObserverKind* kind = nullptr;  // observer/kinds.cpp
  View view = View::kStereo;
};

// The valid names, for the configuration schema.
std::vector<std::string> ObserverNames();
ObserverSpec ParseObserver(const std::string& name);
std::string ViewName(View view);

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
  // cube^3 x (cube Js): the msCHO's volume map, the slice channels on every depth slice (made
  // from slice_channels by the set).
  Eigen::MatrixXd slice_block;
};

struct HotellingTemplate;

// A kind of observer: the inputs it reads, its features (a linear map of its input, or the
// input itself), the rule that makes its template, and the shapes its channels are written in.
// Each kind is a type in observer/kinds.cpp, registered in ObserverKinds(); adding one touches
// that file alone.
class ObserverKind {
 public:
  virtual ~ObserverKind() = default;
  // "hotelling", and the views it reads.
  virtual std::string name() const = 0;
  virtual std::vector<View> views() const = 0;
  virtual Rule rule() const = 0;
  // Whether it takes observer.internal_noise; whether it is the ideal linear observer of its
  // input (the efficiencies' reference).
  virtual bool internal_noise() const = 0;
  virtual bool ideal() const { return false; }
  // What it reads beyond its input, from the configuration, into `maps`, for the views listed
  // (`views`, once per set): channels, the eye filter. `maps.channels` (the 2D channels of
  // observer.channels) is already there.
  virtual void AddMaps(const Config& config, const ObserverSettings& settings,
                       const std::vector<View>& views, FeatureMaps& maps) const;
  // What the set makes of the maps it is given (the msCHO's slice block), and the checks that
  // they hold what the kind reads at `view`.
  virtual void Complete(FeatureMaps& maps, const ObserverSettings& settings) const;
  virtual void CheckMaps(const FeatureMaps& maps, View view,
                         const ObserverSettings& settings) const;
  // Its linear map of one eye's region (the right's when `right`) or of the volume's cube, one
  // column per feature; null: the input itself.
  virtual const Eigen::MatrixXd* EyeMap(const FeatureMaps& maps, bool right) const;
  virtual const Eigen::MatrixXd* VolumeMap(const FeatureMaps& maps) const;
  // Its channel profiles as the results show them, each one column per channel over its input
  // (the binocular CHO's: the left eye's, then the right eye's); none when unchannelized.
  virtual std::vector<const Eigen::MatrixXd*> Profiles(const FeatureMaps& maps, View view) const;
  // The shape of one set of profiles in a file, channels first: (J, roi, roi) on pixels,
  // (J, s, s, s) for 3D channels, (J, s, s) per slice.
  virtual std::vector<int64_t> ProfileShape(View view, int64_t channels, int64_t roi,
                                            int64_t cube) const;
  // The largest covariance its rule inverts, for `dimension` features (0: none).
  virtual Eigen::Index InvertedDimension(Eigen::Index dimension, const FeatureMaps& maps,
                                         const ObserverSettings& settings) const;
  // Its template from its features' training moments.
  virtual HotellingTemplate Train(const stats::ClassMoments& absent,
                                  const stats::ClassMoments& present, const std::string& name,
                                  const FeatureMaps& maps, const ObserverSettings& settings,
                                  double internal_noise) const = 0;
};

// Every kind, in the order the configuration lists them.
const std::vector<const ObserverKind*>& ObserverKinds();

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
  // Observer o's channel profiles on its input (ObserverKind::Profiles).
  std::vector<const Eigen::MatrixXd*> ChannelProfiles(size_t o) const;

 private:
  // Observer o's map of one eye's ROI or of the volume; null: the input itself.
  const Eigen::MatrixXd* EyeMap(size_t o, bool right) const;
  const Eigen::MatrixXd* VolumeMap(size_t o) const;

  std::vector<ObserverSpec> specs_;
  FeatureMaps maps_;
  ObserverSettings settings_;
  uint64_t seed_;
  Eigen::Index roi_pixels_, volume_voxels_;
};

}  // namespace stereobs::observer
