#include "stereobs/observer/observer_set.h"

#include <cmath>

#include "stereobs/core/check.h"
#include "stereobs/core/error.h"
#include "stereobs/stats/snr.h"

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
                         ObserverSettings settings, uint64_t seed)
    : specs_(std::move(specs)),
      channels_(std::move(channels)),
      settings_(settings),
      seed_(seed),
      roi_pixels_(settings.roi_size * settings.roi_size),
      volume_voxels_(settings.volume_roi_size * settings.volume_roi_size *
                     settings.volume_roi_size) {
  STEREOBS_CHECK(settings_.roi_size > 0 && settings_.volume_roi_size > 0);
  STEREOBS_CHECK(settings_.train_fraction > 0 && settings_.train_fraction < 1);
  STEREOBS_CHECK(settings_.confidence > 0 && settings_.confidence < 1);
  for (const ObserverSpec& s : specs_)
    if (s.kind == Kind::kCho) STEREOBS_CHECK_EQ(channels_.rows(), roi_pixels_);
}

ImageSplit ObserverSet::Split(int64_t images_per_class) const {
  const ObserverSettings& s = settings_;
  ImageSplit split;
  split.train = s.resubstitution ? images_per_class
                                 : static_cast<int64_t>(std::floor(
                                       s.train_fraction * static_cast<double>(images_per_class)));
  split.first_test = s.resubstitution ? 0 : split.train;
  split.test = images_per_class - split.first_test;
  if (split.test < 2 || split.train < 2)
    throw Error("leaves fewer than 2 training or test images per class");
  for (size_t o = 0; o < specs_.size(); ++o) {
    const int64_t needed = stats::MinimumTrainingImages(Dimension(o));
    if (2 * split.train < needed)
      throw Error(
          "observer '" + specs_[o].name + "' has " + std::to_string(Dimension(o)) +
          " dimensions and needs at least " + std::to_string(needed) + " training images (" +
          std::to_string(needed / 2) + " per class), it would have " +
          std::to_string(2 * split.train) + "; raise study.images_per_class to at least " +
          std::to_string(static_cast<int64_t>(std::ceil(
              static_cast<double>(needed / 2) / (s.resubstitution ? 1.0 : s.train_fraction)))) +
          " or shrink observer.roi_size");
  }
  return split;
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
