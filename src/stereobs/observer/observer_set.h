// The observers of a study and the inputs each one reads.
//
// A view names the input: "stereo" (both eyes' regions of interest, L_l (+) L_r, eq 8), "left",
// "right", or "volume" (the raw voxels around the signal, before S_g: the information before
// visualization). Kinds: "hotelling" reads the pixels themselves, "cho" the channel outputs of
// each eye's region (the stereo CHO concatenates both eyes'). Names are "kind:view", for example
// "hotelling:stereo" or "cho:left".
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <string>
#include <vector>

namespace stereobs::observer {

enum class View { kStereo, kLeft, kRight, kVolume };
enum class Kind { kHotelling, kCho };

struct ObserverSpec {
  std::string name;
  Kind kind = Kind::kHotelling;
  View view = View::kStereo;
};

// The valid names, for the configuration schema.
std::vector<std::string> ObserverNames();
ObserverSpec ParseObserver(const std::string& name);
std::string ViewName(View view);

struct ObserverInputs {
  Eigen::VectorXd left, right;  // ROI pixels, row by row
  Eigen::VectorXd volume;       // voxels of the cube around the signal
};

// How the observers are trained and tested ([observer] keys other than the list and channels).
struct ObserverSettings {
  int64_t roi_size = 16;        // pixels, each eye's square region of interest
  int64_t volume_roi_size = 6;  // voxels, the volume observer's cube
  double train_fraction = 0.5;  // of each class's images, for training
  bool resubstitution = false;  // test on the training images themselves
  double confidence = 0.95;     // of the intervals
  double internal_noise = 0;    // CHO: added channel variance, a fraction of each channel's
};

// Which images of each class train and which test: images 0 .. train - 1 train, images
// first_test .. first_test + test - 1 test.
struct ImageSplit {
  int64_t train = 0, first_test = 0, test = 0;
};

class ObserverSet {
 public:
  // `channels`: the channel matrix (roi_size^2 x J) for CHO observers; may be empty when none.
  // `seed`: of the internal noise's streams.
  ObserverSet(std::vector<ObserverSpec> specs, Eigen::MatrixXd channels, ObserverSettings settings,
              uint64_t seed);

  // The split of images_per_class images per class; an Error when it leaves fewer than 2
  // training or test images per class, or too few training images for an observer's dimension.
  ImageSplit Split(int64_t images_per_class) const;

  size_t size() const { return specs_.size(); }
  const ObserverSpec& spec(size_t o) const { return specs_[o]; }
  Eigen::Index Dimension(size_t o) const;
  Eigen::VectorXd Features(size_t o, const ObserverInputs& inputs) const;
  bool NeedsVolume() const;
  const ObserverSettings& settings() const { return settings_; }
  const Eigen::MatrixXd& channels() const { return channels_; }
  uint64_t seed() const { return seed_; }

 private:
  std::vector<ObserverSpec> specs_;
  Eigen::MatrixXd channels_;
  ObserverSettings settings_;
  uint64_t seed_;
  Eigen::Index roi_pixels_, volume_voxels_;
};

}  // namespace stereobs::observer
