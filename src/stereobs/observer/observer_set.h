// The observers of a study and the inputs each one reads.
//
// A view names the input: "stereo" (both eyes' regions of interest, L_l (+) L_r, eq 8), "left",
// "right", or "volume" (the raw voxels around the signal, before S_g: the information before
// visualization). Kinds: "hotelling" reads the pixels themselves, "cho" the channel outputs of
// each eye's region (the stereo CHO concatenates both eyes'). Names are "kind:view", for example
// "hotelling:stereo" or "cho:left".
#pragma once

#include <Eigen/Dense>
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

class ObserverSet {
 public:
  // `channels`: the channel matrix (roi_size^2 x J) for CHO observers; may be empty when none.
  ObserverSet(std::vector<ObserverSpec> specs, Eigen::MatrixXd channels, Eigen::Index roi_pixels,
              Eigen::Index volume_voxels);

  size_t size() const { return specs_.size(); }
  const ObserverSpec& spec(size_t o) const { return specs_[o]; }
  Eigen::Index Dimension(size_t o) const;
  Eigen::VectorXd Features(size_t o, const ObserverInputs& inputs) const;
  bool NeedsVolume() const;

 private:
  std::vector<ObserverSpec> specs_;
  Eigen::MatrixXd channels_;
  Eigen::Index roi_pixels_, volume_voxels_;
};

}  // namespace stereobs::observer
