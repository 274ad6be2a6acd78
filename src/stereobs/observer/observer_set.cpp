#include "stereobs/observer/observer_set.h"

#include "stereobs/core/check.h"
#include "stereobs/core/error.h"

namespace stereobs::observer {

std::vector<std::string> ObserverNames() {
  return {"hotelling:stereo", "hotelling:left", "hotelling:right", "hotelling:volume",
          "cho:stereo",       "cho:left",       "cho:right"};
}

ObserverSpec ParseObserver(const std::string& name) {
  const size_t colon = name.find(':');
  const std::string kind = name.substr(0, colon),
                    view = colon == std::string::npos ? "" : name.substr(colon + 1);
  ObserverSpec s;
  s.name = name;
  if (kind == "hotelling")
    s.kind = Kind::kHotelling;
  else if (kind == "cho")
    s.kind = Kind::kCho;
  else
    throw Error("unknown observer '" + name + "' (kinds: hotelling, cho)");
  if (view == "stereo")
    s.view = View::kStereo;
  else if (view == "left")
    s.view = View::kLeft;
  else if (view == "right")
    s.view = View::kRight;
  else if (view == "volume" && s.kind == Kind::kHotelling)
    s.view = View::kVolume;
  else
    throw Error("unknown view in observer '" + name +
                "' (views: stereo, left, right; volume for hotelling)");
  return s;
}

std::string ViewName(View view) {
  switch (view) {
    case View::kStereo:
      return "stereo";
    case View::kLeft:
      return "left";
    case View::kRight:
      return "right";
    case View::kVolume:
      return "volume";
  }
  return "?";
}

ObserverSet::ObserverSet(std::vector<ObserverSpec> specs, Eigen::MatrixXd channels,
                         Eigen::Index roi_pixels, Eigen::Index volume_voxels)
    : specs_(std::move(specs)),
      channels_(std::move(channels)),
      roi_pixels_(roi_pixels),
      volume_voxels_(volume_voxels) {
  for (const ObserverSpec& s : specs_)
    if (s.kind == Kind::kCho) STEREOBS_CHECK_EQ(channels_.rows(), roi_pixels_);
}

Eigen::Index ObserverSet::Dimension(size_t o) const {
  const ObserverSpec& s = specs_[o];
  const Eigen::Index per_eye = s.kind == Kind::kCho ? channels_.cols() : roi_pixels_;
  switch (s.view) {
    case View::kStereo:
      return 2 * per_eye;
    case View::kLeft:
    case View::kRight:
      return per_eye;
    case View::kVolume:
      return volume_voxels_;
  }
  return 0;
}

bool ObserverSet::NeedsVolume() const {
  for (const ObserverSpec& s : specs_)
    if (s.view == View::kVolume) return true;
  return false;
}

Eigen::VectorXd ObserverSet::Features(size_t o, const ObserverInputs& in) const {
  const ObserverSpec& s = specs_[o];
  auto eye = [&](const Eigen::VectorXd& roi) -> Eigen::VectorXd {
    return s.kind == Kind::kCho ? Eigen::VectorXd(channels_.transpose() * roi) : roi;
  };
  switch (s.view) {
    case View::kLeft:
      return eye(in.left);
    case View::kRight:
      return eye(in.right);
    case View::kVolume:
      return in.volume;
    case View::kStereo: {
      const Eigen::VectorXd l = eye(in.left), r = eye(in.right);
      Eigen::VectorXd both(l.size() + r.size());
      both << l, r;
      return both;
    }
  }
  return {};
}

}  // namespace stereobs::observer
