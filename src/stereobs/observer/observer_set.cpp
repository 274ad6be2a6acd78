#include "stereobs/observer/observer_set.h"

#include <algorithm>
#include <cmath>

#include "stereobs/core/check.h"
#include "stereobs/core/error.h"
#include "stereobs/stats/snr.h"

namespace stereobs::observer {
namespace {

struct KindInfo {
  Kind kind;
  const char* name;
  std::vector<View> views;
};

const std::vector<KindInfo>& Kinds() {
  static const std::vector<KindInfo> kinds = {
      {Kind::kHotelling, "hotelling", {View::kStereo, View::kLeft, View::kRight, View::kVolume}},
      {Kind::kCho, "cho", {View::kStereo, View::kLeft, View::kRight, View::kVolume}},
      {Kind::kNpw, "npw", {View::kStereo, View::kLeft, View::kRight, View::kVolume}},
      {Kind::kNpwe, "npwe", {View::kStereo, View::kLeft, View::kRight}},
      {Kind::kBinocularCho, "bcho", {View::kStereo}},
      {Kind::kMsChoA, "mscho_a", {View::kVolume}},
      {Kind::kMsChoB, "mscho_b", {View::kVolume}},
      {Kind::kMsChoC, "mscho_c", {View::kVolume}},
  };
  return kinds;
}

}  // namespace

std::vector<std::string> ObserverNames() {
  std::vector<std::string> names;
  for (const KindInfo& k : Kinds())
    for (View v : k.views) names.push_back(std::string(k.name) + ":" + ViewName(v));
  return names;
}

ObserverSpec ParseObserver(const std::string& name) {
  const size_t colon = name.find(':');
  const std::string kind = name.substr(0, colon),
                    view = colon == std::string::npos ? "" : name.substr(colon + 1);
  std::string kinds;
  for (const KindInfo& k : Kinds()) {
    kinds += std::string(kinds.empty() ? "" : ", ") + k.name;
    if (kind != k.name) continue;
    std::string views;
    for (View v : k.views) {
      views += (views.empty() ? "" : ", ") + ViewName(v);
      if (view == ViewName(v)) return {name, k.kind, v};
    }
    throw Error("unknown view in observer '" + name + "' (" + k.name + " reads " + views + ")");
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

std::string KindName(Kind kind) {
  for (const KindInfo& k : Kinds())
    if (k.kind == kind) return k.name;
  return "?";
}

Rule RuleOf(Kind kind) {
  switch (kind) {
    case Kind::kNpw:
    case Kind::kNpwe:
      return Rule::kMatched;
    case Kind::kMsChoA:
    case Kind::kMsChoB:
      return Rule::kTwoStage;
    default:
      return Rule::kHotelling;
  }
}

bool HasInternalNoise(Kind kind) { return kind != Kind::kHotelling && kind != Kind::kNpw; }

ObserverSet::ObserverSet(std::vector<ObserverSpec> specs, Eigen::MatrixXd channels,
                         ObserverSettings settings, uint64_t seed)
    : ObserverSet(std::move(specs), FeatureMaps{std::move(channels), {}, {}, {}, {}, {}}, settings,
                  seed) {}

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
  const int64_t s = settings_.volume_roi_size;
  bool slices = false;
  for (const ObserverSpec& spec : specs_) {
    switch (spec.kind) {
      case Kind::kCho:
        if (spec.view == View::kVolume)
          STEREOBS_CHECK_EQ(maps_.volume_channels.rows(), volume_voxels_);
        else
          STEREOBS_CHECK_EQ(maps_.channels.rows(), roi_pixels_);
        break;
      case Kind::kBinocularCho:
        STEREOBS_CHECK_EQ(maps_.binocular_left.rows(), roi_pixels_);
        STEREOBS_CHECK_EQ(maps_.binocular_right.rows(), roi_pixels_);
        STEREOBS_CHECK_EQ(maps_.binocular_left.cols(), maps_.binocular_right.cols());
        break;
      case Kind::kNpwe:
        STEREOBS_CHECK_EQ(maps_.eye_filter.rows(), roi_pixels_);
        STEREOBS_CHECK_EQ(maps_.eye_filter.cols(), roi_pixels_);
        break;
      case Kind::kMsChoA:
      case Kind::kMsChoB:
      case Kind::kMsChoC:
        STEREOBS_CHECK_EQ(maps_.slice_channels.rows(), s * s);
        slices = true;
        break;
      default:
        break;
    }
  }
  if (slices) {
    // Slice k of the cube (constant z, the viewing direction) is voxels k s^2 .. (k + 1) s^2 - 1.
    const Eigen::Index j = maps_.slice_channels.cols();
    slice_block_ = Eigen::MatrixXd::Zero(volume_voxels_, s * j);
    for (int64_t k = 0; k < s; ++k)
      slice_block_.block(k * s * s, k * j, s * s, j) = maps_.slice_channels;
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
  switch (specs_[o].kind) {
    case Kind::kCho:
      return &maps_.channels;
    case Kind::kBinocularCho:
      return right ? &maps_.binocular_right : &maps_.binocular_left;
    default:
      return nullptr;
  }
}

const Eigen::MatrixXd* ObserverSet::VolumeMap(size_t o) const {
  switch (specs_[o].kind) {
    case Kind::kCho:
      return &maps_.volume_channels;
    case Kind::kMsChoA:
    case Kind::kMsChoB:
    case Kind::kMsChoC:
      return &slice_block_;
    default:
      return nullptr;
  }
}

const Eigen::MatrixXd* ObserverSet::ChannelProfiles(size_t o) const {
  if (specs_[o].kind == Kind::kMsChoA || specs_[o].kind == Kind::kMsChoB ||
      specs_[o].kind == Kind::kMsChoC)
    return &maps_.slice_channels;
  return specs_[o].view == View::kVolume ? VolumeMap(o) : EyeMap(o, false);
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
  switch (RuleOf(specs_[o].kind)) {
    case Rule::kHotelling:
      return Dimension(o);
    case Rule::kMatched:
      return 0;
    case Rule::kTwoStage:
      return std::max<Eigen::Index>(slice_features(), slices());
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
