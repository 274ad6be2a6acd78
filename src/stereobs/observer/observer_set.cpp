#include "stereobs/observer/observer_set.h"

#include <algorithm>
#include <cmath>

#include "stereobs/core/check.h"
#include "stereobs/core/error.h"
#include "stereobs/stats/snr.h"

namespace stereobs::observer {
std::vector<std::string> ObserverNames() {
  std::vector<std::string> names;
  for (const ObserverKind* k : ObserverKinds())
    for (View v : k->views()) names.push_back(k->name() + ":" + ViewName(v));
  return names;
}

ObserverSpec ParseObserver(const std::string& name) {
  const size_t colon = name.find(':');
  const std::string kind = name.substr(0, colon),
                    view = colon == std::string::npos ? "" : name.substr(colon + 1);
  std::string kinds;
  for (const ObserverKind* k : ObserverKinds()) {
    kinds += (kinds.empty() ? "" : ", ") + k->name();
    if (kind != k->name()) continue;
    std::string views;
    for (View v : k->views()) {
      views += (views.empty() ? "" : ", ") + ViewName(v);
      if (view == ViewName(v)) return {name, k, v};
    }
    throw Error("unknown view in observer '" + name + "' (" + k->name() + " reads " + views + ")");
  }
  throw Error("unknown observer '" + name + "' (kinds: " + kinds + ")");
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
    : ObserverSet(std::move(specs), FeatureMaps{std::move(channels), {}, {}, {}, {}, {}, {}},
                  settings, seed) {}

ObserverSet::ObserverSet(std::vector<ObserverSpec> specs, FeatureMaps maps,
                         ObserverSettings settings, uint64_t seed)
    : specs_(std::move(specs)),
      maps_(std::move(maps)),
      settings_(settings),
      seed_(seed),
      roi_pixels_(settings.roi_size * settings.roi_size),
      volume_voxels_(settings.volume_roi_size * settings.volume_roi_size *
                     settings.volume_roi_size) {
  STEREOBS_CHECK(settings_.roi_size > 0 && settings_.volume_roi_size > 0);
  STEREOBS_CHECK(settings_.train_fraction > 0 && settings_.train_fraction < 1);
  STEREOBS_CHECK(settings_.confidence > 0 && settings_.confidence < 1);
  for (size_t o = 0; o < specs_.size(); ++o) {
    STEREOBS_CHECK(specs_[o].kind);
    specs_[o].kind->Complete(maps_, settings_);
    specs_[o].kind->CheckMaps(maps_, specs_[o].view, settings_);
  }
}

ImageSplit SplitCounts(const ObserverSettings& s, int64_t images_per_class) {
  ImageSplit split;
  split.train = s.resubstitution ? images_per_class
                                 : static_cast<int64_t>(std::floor(
                                       s.train_fraction * static_cast<double>(images_per_class)));
  split.first_test = s.resubstitution ? 0 : split.train;
  split.test = images_per_class - split.first_test;
  return split;
}

ImageSplit ObserverSet::Split(int64_t images_per_class) const {
  const ObserverSettings& s = settings_;
  const ImageSplit split = SplitCounts(s, images_per_class);
  if (split.test < 2 || split.train < 2)
    throw Error("leaves fewer than 2 training or test images per class");
  for (size_t o = 0; o < specs_.size(); ++o) {
    if (InvertedDimension(o) == 0) continue;
    const int64_t needed = stats::MinimumTrainingImages(InvertedDimension(o));
    if (2 * split.train < needed)
      throw Error(
          "observer '" + specs_[o].name + "' has " + std::to_string(InvertedDimension(o)) +
          " dimensions and needs at least " + std::to_string(needed) + " training images (" +
          std::to_string(needed / 2) + " per class), it would have " +
          std::to_string(2 * split.train) + "; raise study.images_per_class to at least " +
          std::to_string(static_cast<int64_t>(std::ceil(
              static_cast<double>(needed / 2) / (s.resubstitution ? 1.0 : s.train_fraction)))) +
          " or shrink observer.roi_size");
  }
  return split;
}

const Eigen::MatrixXd* ObserverSet::EyeMap(size_t o, bool right) const {
  return specs_[o].kind->EyeMap(maps_, right);
}

const Eigen::MatrixXd* ObserverSet::VolumeMap(size_t o) const {
  return specs_[o].kind->VolumeMap(maps_);
}

std::vector<const Eigen::MatrixXd*> ObserverSet::ChannelProfiles(size_t o) const {
  return specs_[o].kind->Profiles(maps_, specs_[o].view);
}

Eigen::Index ObserverSet::Dimension(size_t o) const {
  const ObserverSpec& s = specs_[o];
  auto eye = [&](bool right) {
    const Eigen::MatrixXd* map = EyeMap(o, right);
    return map ? map->cols() : roi_pixels_;
  };
  switch (s.view) {
    case View::kStereo:
      return eye(false) + eye(true);
    case View::kLeft:
      return eye(false);
    case View::kRight:
      return eye(true);
    case View::kVolume: {
      const Eigen::MatrixXd* map = VolumeMap(o);
      return map ? map->cols() : volume_voxels_;
    }
  }
  return 0;
}

Eigen::Index ObserverSet::InvertedDimension(size_t o) const {
  return specs_[o].kind->InvertedDimension(Dimension(o), maps_, settings_);
}

bool ObserverSet::NeedsVolume() const {
  for (const ObserverSpec& s : specs_)
    if (s.view == View::kVolume) return true;
  return false;
}

Eigen::VectorXd ObserverSet::Features(size_t o, const ObserverInputs& in) const {
  const ObserverSpec& s = specs_[o];
  auto eye = [&](const Eigen::VectorXd& roi, bool right) -> Eigen::VectorXd {
    const Eigen::MatrixXd* map = EyeMap(o, right);
    return map ? Eigen::VectorXd(map->transpose() * roi) : roi;
  };
  switch (s.view) {
    case View::kLeft:
      return eye(in.left, false);
    case View::kRight:
      return eye(in.right, true);
    case View::kVolume: {
      const Eigen::MatrixXd* map = VolumeMap(o);
      return map ? Eigen::VectorXd(map->transpose() * in.volume) : in.volume;
    }
    case View::kStereo: {
      const Eigen::VectorXd l = eye(in.left, false), r = eye(in.right, true);
      Eigen::VectorXd both(l.size() + r.size());
      both << l, r;
      return both;
    }
  }
  return {};
}

Eigen::VectorXd ObserverSet::InputTemplate(size_t o, const Eigen::VectorXd& w) const {
  STEREOBS_CHECK_EQ(w.size(), Dimension(o));
  auto eye = [&](const Eigen::VectorXd& part, bool right) -> Eigen::VectorXd {
    const Eigen::MatrixXd* map = EyeMap(o, right);
    return map ? Eigen::VectorXd(*map * part) : part;
  };
  switch (specs_[o].view) {
    case View::kLeft:
      return eye(w, false);
    case View::kRight:
      return eye(w, true);
    case View::kVolume: {
      const Eigen::MatrixXd* map = VolumeMap(o);
      return map ? Eigen::VectorXd(*map * w) : w;
    }
    case View::kStereo: {
      const Eigen::Index half = EyeMap(o, false) ? EyeMap(o, false)->cols() : roi_pixels_;
      Eigen::VectorXd both(2 * roi_pixels_);
      both << eye(w.head(half), false), eye(w.tail(w.size() - half), true);
      return both;
    }
  }
  return {};
}

}  // namespace stereobs::observer
