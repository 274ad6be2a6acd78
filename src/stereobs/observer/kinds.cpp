// The kinds of observer (observer_set.h ObserverKind): one type each, registered in
// ObserverKinds(). A new kind is a class here and a line in the registry.
#include <algorithm>

#include "stereobs/core/check.h"
#include "stereobs/core/error.h"
#include "stereobs/observer/channels.h"
#include "stereobs/observer/hotelling.h"
#include "stereobs/observer/observer_config.h"
#include "stereobs/observer/observer_set.h"

namespace stereobs::observer {

void ObserverKind::AddMaps(const Config&, const ObserverSettings&, const std::vector<View>&,
                           FeatureMaps&) const {}

void ObserverKind::Complete(FeatureMaps&, const ObserverSettings&) const {}

void ObserverKind::CheckMaps(const FeatureMaps&, View, const ObserverSettings&) const {}

const Eigen::MatrixXd* ObserverKind::EyeMap(const FeatureMaps&, bool) const { return nullptr; }

const Eigen::MatrixXd* ObserverKind::VolumeMap(const FeatureMaps&) const { return nullptr; }

std::vector<const Eigen::MatrixXd*> ObserverKind::Profiles(const FeatureMaps& maps,
                                                           View view) const {
  const Eigen::MatrixXd* map = view == View::kVolume ? VolumeMap(maps) : EyeMap(maps, false);
  if (!map) return {};
  return {map};
}

std::vector<int64_t> ObserverKind::ProfileShape(View view, int64_t channels, int64_t roi,
                                                int64_t cube) const {
  if (view == View::kVolume) return {channels, cube, cube, cube};
  return {channels, roi, roi};
}

Eigen::Index ObserverKind::InvertedDimension(Eigen::Index dimension, const FeatureMaps&,
                                             const ObserverSettings&) const {
  return rule() == Rule::kHotelling ? dimension : 0;
}

namespace {

const std::vector<View> kAllViews = {View::kStereo, View::kLeft, View::kRight, View::kVolume};

bool Reads(const std::vector<View>& views, View v) {
  return std::find(views.begin(), views.end(), v) != views.end();
}

// A template K^-1 ds on the features.
class HotellingRule : public ObserverKind {
 public:
  Rule rule() const override { return Rule::kHotelling; }
  HotellingTemplate Train(const stats::ClassMoments& absent, const stats::ClassMoments& present,
                          const std::string& name, const FeatureMaps&, const ObserverSettings&,
                          double internal) const override {
    return TrainHotelling(absent, present, name, internal);
  }
};

// The ideal linear observer of its input: the pixels or voxels themselves (eq 9).
class Hotelling final : public HotellingRule {
 public:
  std::string name() const override { return "hotelling"; }
  std::vector<View> views() const override { return kAllViews; }
  bool internal_noise() const override { return false; }
  bool ideal() const override { return true; }
};

// 2D channel outputs U^T roi of each eye, or 3D Laguerre-Gauss channels on the volume.
class Cho final : public HotellingRule {
 public:
  std::string name() const override { return "cho"; }
  std::vector<View> views() const override { return kAllViews; }
  bool internal_noise() const override { return true; }
  void AddMaps(const Config& c, const ObserverSettings& s, const std::vector<View>& views,
               FeatureMaps& maps) const override {
    if (Reads(views, View::kVolume))
      maps.volume_channels = LaguerreGaussChannels3d(
          s.volume_roi_size, static_cast<int>(c.GetInt("observer.volume_channel_count")),
          c.GetFloat("observer.volume_lg_width"));
  }
  void CheckMaps(const FeatureMaps& maps, View view, const ObserverSettings& s) const override {
    if (view == View::kVolume)
      STEREOBS_CHECK_EQ(maps.volume_channels.rows(),
                        s.volume_roi_size * s.volume_roi_size * s.volume_roi_size);
    else
      STEREOBS_CHECK_EQ(maps.channels.rows(), s.roi_size * s.roi_size);
  }
  const Eigen::MatrixXd* EyeMap(const FeatureMaps& maps, bool) const override {
    return &maps.channels;
  }
  const Eigen::MatrixXd* VolumeMap(const FeatureMaps& maps) const override {
    return &maps.volume_channels;
  }
};

// The binocular CHO: channel pairs shifted by +- d / 2 in the two eyes, at a set of
// disparities d, on the stereo pair.
class BinocularCho final : public HotellingRule {
 public:
  std::string name() const override { return "bcho"; }
  std::vector<View> views() const override { return {View::kStereo}; }
  bool internal_noise() const override { return true; }
  void AddMaps(const Config& c, const ObserverSettings& s, const std::vector<View>&,
               FeatureMaps& maps) const override {
    const std::vector<double>& disparities = c.GetFloatList("observer.disparities");
    if (disparities.empty()) c.Fail("observer.disparities", "bcho needs at least one disparity");
    for (size_t i = 0; i < disparities.size(); ++i)
      for (size_t j = 0; j < i; ++j)
        if (disparities[i] == disparities[j])
          c.Fail("observer.disparities",
                 "disparity " + FormatConfigValue(disparities[i]) + " is listed twice");
    const Eigen::Index j = maps.channels.cols(), p = maps.channels.rows();
    maps.binocular_left.resize(p, j * static_cast<Eigen::Index>(disparities.size()));
    maps.binocular_right.resizeLike(maps.binocular_left);
    for (size_t d = 0; d < disparities.size(); ++d) {
      const auto column = static_cast<Eigen::Index>(d) * j;
      maps.binocular_left.middleCols(column, j) = CreateChannels(c, s.roi_size, disparities[d] / 2);
      maps.binocular_right.middleCols(column, j) =
          CreateChannels(c, s.roi_size, -disparities[d] / 2);
    }
  }
  void CheckMaps(const FeatureMaps& maps, View, const ObserverSettings& s) const override {
    STEREOBS_CHECK_EQ(maps.binocular_left.rows(), s.roi_size * s.roi_size);
    STEREOBS_CHECK_EQ(maps.binocular_right.rows(), s.roi_size * s.roi_size);
    STEREOBS_CHECK_EQ(maps.binocular_left.cols(), maps.binocular_right.cols());
  }
  const Eigen::MatrixXd* EyeMap(const FeatureMaps& maps, bool right) const override {
    return right ? &maps.binocular_right : &maps.binocular_left;
  }
  std::vector<const Eigen::MatrixXd*> Profiles(const FeatureMaps& maps, View) const override {
    return {&maps.binocular_left, &maps.binocular_right};
  }
};

// The non-prewhitening matched filter: template ds on the pixels or voxels.
class Npw final : public ObserverKind {
 public:
  std::string name() const override { return "npw"; }
  std::vector<View> views() const override { return kAllViews; }
  Rule rule() const override { return Rule::kMatched; }
  bool internal_noise() const override { return false; }
  HotellingTemplate Train(const stats::ClassMoments& absent, const stats::ClassMoments& present,
                          const std::string& name, const FeatureMaps&, const ObserverSettings&,
                          double internal) const override {
    return TrainMatched(
        absent, present, name, [](const Eigen::VectorXd& ds) { return ds; }, internal);
  }
};

// NPW with an eye filter E: template E^T E ds on each eye's pixels.
class Npwe final : public ObserverKind {
 public:
  std::string name() const override { return "npwe"; }
  std::vector<View> views() const override { return {View::kStereo, View::kLeft, View::kRight}; }
  Rule rule() const override { return Rule::kMatched; }
  bool internal_noise() const override { return true; }
  void AddMaps(const Config& c, const ObserverSettings& s, const std::vector<View>&,
               FeatureMaps& maps) const override {
    if (s.roi_size > 64)
      c.Fail("observer.roi_size", "NPWE's eye filter is built for regions up to 64 pixels");
    EyeFilterParams e;
    e.n = c.GetFloat("observer.eye_filter_n");
    e.c = c.GetFloat("observer.eye_filter_c");
    e.g = c.GetFloat("observer.eye_filter_g");
    maps.eye_filter = EyeFilterMatrix(s.roi_size, PixelsPerDegree(c), e);
  }
  void CheckMaps(const FeatureMaps& maps, View, const ObserverSettings& s) const override {
    STEREOBS_CHECK_EQ(maps.eye_filter.rows(), s.roi_size * s.roi_size);
    STEREOBS_CHECK_EQ(maps.eye_filter.cols(), s.roi_size * s.roi_size);
  }
  HotellingTemplate Train(const stats::ClassMoments& absent, const stats::ClassMoments& present,
                          const std::string& name, const FeatureMaps& maps, const ObserverSettings&,
                          double internal) const override {
    // E^T E on each eye's pixels (E symmetric).
    const Eigen::MatrixXd& e = maps.eye_filter;
    return TrainMatched(
        absent, present, name,
        [&](const Eigen::VectorXd& ds) -> Eigen::VectorXd {
          Eigen::VectorXd w(ds.size());
          for (Eigen::Index begin = 0; begin < ds.size(); begin += e.rows())
            w.segment(begin, e.rows()) = e * (e * ds.segment(begin, e.rows()));
          return w;
        },
        internal);
  }
};

// The multi-slice CHO (Platisa et al. 2011): 2D Laguerre-Gauss channels on each depth slice of
// the volume's cube.
class MultiSliceCho : public ObserverKind {
 public:
  std::vector<View> views() const override { return {View::kVolume}; }
  bool internal_noise() const override { return true; }
  void AddMaps(const Config& c, const ObserverSettings& s, const std::vector<View>&,
               FeatureMaps& maps) const override {
    maps.slice_channels = LaguerreGaussChannels(
        s.volume_roi_size, static_cast<int>(c.GetInt("observer.volume_channel_count")),
        c.GetFloat("observer.volume_lg_width"));
  }
  void Complete(FeatureMaps& maps, const ObserverSettings& s) const override {
    if (maps.slice_block.size() > 0) return;
    // Slice k of the cube (constant z, the viewing direction) is voxels k s^2 .. (k + 1) s^2 - 1.
    const int64_t n = s.volume_roi_size;
    const Eigen::Index j = maps.slice_channels.cols();
    maps.slice_block = Eigen::MatrixXd::Zero(n * n * n, n * j);
    for (int64_t k = 0; k < n; ++k)
      maps.slice_block.block(k * n * n, k * j, n * n, j) = maps.slice_channels;
  }
  void CheckMaps(const FeatureMaps& maps, View, const ObserverSettings& s) const override {
    STEREOBS_CHECK_EQ(maps.slice_channels.rows(), s.volume_roi_size * s.volume_roi_size);
  }
  const Eigen::MatrixXd* VolumeMap(const FeatureMaps& maps) const override {
    return &maps.slice_block;
  }
  std::vector<const Eigen::MatrixXd*> Profiles(const FeatureMaps& maps, View) const override {
    return {&maps.slice_channels};
  }
  std::vector<int64_t> ProfileShape(View, int64_t channels, int64_t, int64_t cube) const override {
    return {channels, cube, cube};
  }
};

// a: each slice its own 2D CHO, b: the central slice's for all; then a Hotelling observer on
// the slice statistics.
class MultiSliceChoTwoStage final : public MultiSliceCho {
 public:
  explicit MultiSliceChoTwoStage(bool central) : central_(central) {}
  std::string name() const override { return central_ ? "mscho_b" : "mscho_a"; }
  Rule rule() const override { return Rule::kTwoStage; }
  Eigen::Index InvertedDimension(Eigen::Index, const FeatureMaps& maps,
                                 const ObserverSettings& s) const override {
    return std::max<Eigen::Index>(maps.slice_channels.cols(), s.volume_roi_size);
  }
  HotellingTemplate Train(const stats::ClassMoments& absent, const stats::ClassMoments& present,
                          const std::string& name, const FeatureMaps&, const ObserverSettings& s,
                          double internal) const override {
    return TrainTwoStage(absent, present, name, s.volume_roi_size, central_, internal);
  }

 private:
  bool central_;
};

// c: one Hotelling observer on all slices' channel outputs.
class MultiSliceChoJoint final : public MultiSliceCho {
 public:
  std::string name() const override { return "mscho_c"; }
  Rule rule() const override { return Rule::kHotelling; }
  HotellingTemplate Train(const stats::ClassMoments& absent, const stats::ClassMoments& present,
                          const std::string& name, const FeatureMaps&, const ObserverSettings&,
                          double internal) const override {
    return TrainHotelling(absent, present, name, internal);
  }
};

}  // namespace

const std::vector<const ObserverKind*>& ObserverKinds() {
  static const Hotelling hotelling;
  static const Cho cho;
  static const Npw npw;
  static const Npwe npwe;
  static const BinocularCho bcho;
  static const MultiSliceChoTwoStage mscho_a(false), mscho_b(true);
  static const MultiSliceChoJoint mscho_c;
  static const std::vector<const ObserverKind*> kinds = {&hotelling, &cho,     &npw,     &npwe,
                                                         &bcho,      &mscho_a, &mscho_b, &mscho_c};
  return kinds;
}

}  // namespace stereobs::observer
