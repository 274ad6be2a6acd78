#include "stereobs/observer/observer_config.h"

#include <cmath>

#include "stereobs/display/display_config.h"
#include "stereobs/observer/channels.h"

namespace stereobs::observer {

void AddObserverKeys(Schema& s) {
  s.StringList("observer.list",
               {"hotelling:stereo", "hotelling:left", "hotelling:right", "hotelling:volume",
                "cho:stereo", "cho:left"},
               "The observers, as kind:view")
      .OneOf(ObserverNames());
  s.Int("observer.roi_size", 16, "Side of the square region of interest in each eye, pixels")
      .AtLeast(1)
      .AtMost(256);
  s.Int("observer.volume_roi_size", 6,
        "Side of the cube of voxels around the signal that the volume observer reads")
      .AtLeast(1)
      .AtMost(64);
  s.Float("observer.train_fraction", 0.5,
          "Fraction of each class's images that trains the templates; the rest tests them")
      .Above(0)
      .Below(1);
  s.Bool("observer.resubstitution", false,
         "Test on the training images themselves (optimistic) instead of held-out ones");
  // Beyond 1 - 1e-9 the normal and chi-square quantiles of the intervals overflow.
  s.Float("observer.confidence", 0.95, "Confidence level of the intervals")
      .Above(0)
      .AtMost(0.999999999);
  s.String("observer.channels", "lg",
           "CHO channels: Laguerre-Gauss, Gabor, or difference of Gaussians")
      .OneOf({"lg", "gabor", "dog"});
  s.Int("observer.channel_count", 5, "Number of Laguerre-Gauss or DOG channels")
      .AtLeast(1)
      .AtMost(64);
  s.Float("observer.lg_width", 8.0, "Laguerre-Gauss width a, pixels").Above(0);
  s.FloatList("observer.gabor_frequencies", {1.0 / 32, 1.0 / 16, 1.0 / 8},
              "Gabor channel frequencies, cycles per pixel")
      .Above(0)
      .AtMost(0.5);
  s.FloatList("observer.gabor_orientations", {0.0, 45.0, 90.0, 135.0},
              "Gabor channel orientations, degrees");
  s.Float("observer.gabor_width_factor", 0.56, "Gabor envelope width times frequency").Above(0);
  s.Float("observer.dog_sigma0", 0.5, "DOG: smallest scale s0, pixels").Above(0);
  s.Float("observer.dog_alpha", 1.67, "DOG: ratio of successive scales").Above(1);
  s.Float("observer.dog_q", 1.67, "DOG: ratio of the two Gaussians of a channel").Above(1);
  s.Float("observer.internal_noise", 0.0,
          "Internal noise of the channelized observers and NPWE: added variance of each input "
          "as a fraction of its variance; 0: none")
      .AtLeast(0);
  s.FloatList("observer.disparities", {-2.0, 0.0, 2.0},
              "bcho: disparities of the binocular channel pairs, pixels (left channel d/2 right "
              "of the ROI's centre, right channel d/2 left)");
  s.Int("observer.volume_channel_count", 3,
        "cho:volume: 3D Laguerre-Gauss channels; mscho_*: 2D Laguerre-Gauss channels per slice")
      .AtLeast(1)
      .AtMost(64);
  s.Float("observer.volume_lg_width", 4.0,
          "Laguerre-Gauss width a of the volume observers' channels, voxels")
      .Above(0);
  s.Float("observer.eye_filter_n", 1.3, "NPWE eye filter E(f) = f^n exp(-c f^g): n")
      .Above(0)
      .AtMost(10);
  s.Float("observer.eye_filter_c", 0.04, "NPWE eye filter: c, in degrees^g").Above(0);
  s.Float("observer.eye_filter_g", 2.0, "NPWE eye filter: g").Above(0).AtMost(10);
}

ObserverSettings ReadObserverSettings(const Config& c) {
  ObserverSettings s;
  s.roi_size = c.GetInt("observer.roi_size");
  s.volume_roi_size = c.GetInt("observer.volume_roi_size");
  s.train_fraction = c.GetFloat("observer.train_fraction");
  s.resubstitution = c.GetBool("observer.resubstitution");
  s.confidence = c.GetFloat("observer.confidence");
  s.internal_noise = c.GetFloat("observer.internal_noise");
  return s;
}

Eigen::MatrixXd CreateChannels(const Config& c, int64_t size, double shift_x) {
  const std::string& type = c.GetString("observer.channels");
  const int count = static_cast<int>(c.GetInt("observer.channel_count"));
  if (type == "lg")
    return LaguerreGaussChannels(size, count, c.GetFloat("observer.lg_width"), shift_x);
  if (type == "gabor") {
    std::vector<double> orientations;
    for (double d : c.GetFloatList("observer.gabor_orientations"))
      orientations.push_back(d * M_PI / 180);
    if (orientations.empty() || c.GetFloatList("observer.gabor_frequencies").empty())
      c.Fail("observer.gabor_frequencies", "Gabor channels need frequencies and orientations");
    return GaborChannels(size, c.GetFloatList("observer.gabor_frequencies"), orientations,
                         c.GetFloat("observer.gabor_width_factor"), shift_x);
  }
  return DogChannels(size, count, c.GetFloat("observer.dog_sigma0"),
                     c.GetFloat("observer.dog_alpha"), c.GetFloat("observer.dog_q"), shift_x);
}

double PixelsPerDegree(const Config& c) {
  // One degree of visual angle at the viewing distance spans 2 D tan(0.5 deg) on the screen.
  return 2 * c.GetFloat("display.viewing_distance") * std::tan(M_PI / 360) /
         display::DisplayPixelPitch(c);
}

ObserverSet CreateObserverSet(const Config& c, uint64_t seed) {
  std::vector<ObserverSpec> specs;
  const auto& names = c.GetStringList("observer.list");
  for (size_t i = 0; i < names.size(); ++i) {
    for (size_t j = 0; j < i; ++j)
      if (names[j] == names[i])
        c.Fail("observer.list", "'" + names[i] + "' is listed twice; name each observer once");
    specs.push_back(ParseObserver(names[i]));
  }
  if (specs.empty()) c.Fail("observer.list", "name at least one observer");
  const ObserverSettings settings = ReadObserverSettings(c);
  FeatureMaps maps;
  maps.channels = CreateChannels(c, settings.roi_size);
  // Each kind listed builds what it reads, once, for the views it is listed with.
  for (const ObserverKind* kind : ObserverKinds()) {
    std::vector<View> views;
    for (const ObserverSpec& s : specs)
      if (s.kind == kind) views.push_back(s.view);
    if (!views.empty()) kind->AddMaps(c, settings, views, maps);
  }
  return ObserverSet(std::move(specs), std::move(maps), settings, seed);
}

}  // namespace stereobs::observer
