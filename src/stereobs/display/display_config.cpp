#include "stereobs/display/display_config.h"

namespace stereobs::display {

void AddDisplayKeys(Schema& s) {
  s.String("display.profile", "",
           "A measured display: a shipped profile's name or a profile file (TOML, "
           "docs/display.md; relative to the configuration file); its luminance, crosstalk, "
           "ambient light and glasses replace the crosstalk and luminance keys; empty: none")
      .Path(KeySpec::PathKind::kPathOrName);
  s.Float("display.crosstalk", 0.0,
          "Crosstalk beta for both eyes (eq 3-4); or give crosstalk_left and crosstalk_right")
      .AtLeast(0)
      .AtMost(1)
      .Optional();
  s.Float("display.crosstalk_left", 0.0, "beta_l: fraction of the right image seen by the left eye")
      .AtLeast(0)
      .AtMost(1)
      .Optional();
  s.Float("display.crosstalk_right", 0.0,
          "beta_r: fraction of the left image seen by the right eye")
      .AtLeast(0)
      .AtMost(1)
      .Optional();
  s.Int("display.bits", 0,
        "Bit depth of the display's gray levels: 8, 10 or 12 clip to [0, 1] and quantize; 0: off");
  s.String("display.luminance", "none",
           "Gray level to luminance: none, gamma, or the DICOM GSDF between l_min and l_max")
      .OneOf({"none", "gamma", "gsdf"});
  s.Float("display.gamma", 2.2, "Exponent of the gamma response").Above(0).AtMost(10);
  s.Float("display.l_min", 0.5, "Luminance at gray level 0, cd/m^2").Above(0).AtMost(10000);
  s.Float("display.l_max", 350.0, "Luminance at the top gray level, cd/m^2").Above(0).AtMost(10000);
  s.String("display.technology", "none",
           "Stereo display technology: none, passive (row-interleaved) or active (shutter)")
      .OneOf({"none", "passive", "active"});
  s.String("display.passive_fill", "black",
           "Passive: the other eye's rows are black for this eye, or repeat this eye's rows")
      .OneOf({"black", "repeat"});
  s.Float("display.duty", 0.5, "Active: fraction of time each eye's shutter is open")
      .Above(0)
      .AtMost(1);
  s.Float("display.pixel_pitch", 0.25,
          "Size of one display pixel, mm (the NPWE observer's eye filter; 1 image pixel is 1 "
          "display pixel)")
      .Above(0)
      .AtMost(10);
  s.Float("display.viewing_distance", 500.0,
          "Distance from the eyes to the screen, mm (the NPWE observer's eye filter)")
      .Above(0)
      .AtMost(10000);
  s.Float("display.noise_stddev", 0.0,
          "Display noise per pixel and frame, in the output's units (gray fraction or cd/m^2)")
      .AtLeast(0);
}

namespace {

// The keys a profile replaces, and those it may set instead of the configuration.
constexpr const char* kProfileReplaces[] = {
    "display.crosstalk", "display.crosstalk_left", "display.crosstalk_right",
    "display.luminance", "display.gamma",          "display.l_min",
    "display.l_max"};

}  // namespace

DisplayModel CreateDisplayModel(const Config& c, uint64_t seed) {
  DisplayParams p;
  std::optional<DisplayProfile> profile;
  if (const std::string& name = c.GetString("display.profile"); !name.empty()) {
    try {
      profile = ReadDisplayProfile(name);
    } catch (const Error& e) {
      c.Fail("display.profile", e.what());
    }
    for (const char* key : kProfileReplaces)
      if (!c.IsDefault(key))
        c.Fail(key, "is given by display.profile = '" + name +
                        "' (its luminance and crosstalk); remove one of them");
    auto both = [&](const char* key, bool in_profile) {
      if (in_profile && !c.IsDefault(key))
        c.Fail(key, std::string("is also set by display.profile = '") + name + "'; remove one");
    };
    both("display.technology", profile->technology.has_value());
    both("display.bits", profile->bits.has_value());
    both("display.duty", profile->duty.has_value());
    both("display.pixel_pitch", profile->pixel_pitch.has_value());
    both("display.noise_stddev", profile->noise_stddev.has_value());
  }
  const bool per_eye =
      !c.IsDefault("display.crosstalk_left") || !c.IsDefault("display.crosstalk_right");
  if (per_eye && !c.IsDefault("display.crosstalk"))
    c.Fail("display.crosstalk",
           "give either display.crosstalk (both eyes) or display.crosstalk_left/right");
  if (!profile) {
    p.crosstalk_left =
        per_eye ? c.GetFloat("display.crosstalk_left") : c.GetFloat("display.crosstalk");
    p.crosstalk_right =
        per_eye ? c.GetFloat("display.crosstalk_right") : c.GetFloat("display.crosstalk");
  }

  const int64_t bits = profile && profile->bits ? *profile->bits : c.GetInt("display.bits");
  if (bits != 0 && bits != 8 && bits != 10 && bits != 12)
    c.Fail("display.bits", "supported bit depths are 8, 10 and 12 (0 turns the step off)");
  p.bits = static_cast<int>(bits);

  const std::string& luminance = c.GetString("display.luminance");
  const double l_min = c.GetFloat("display.l_min"), l_max = c.GetFloat("display.l_max");
  if (luminance != "none" && !(l_min < l_max))
    c.Fail("display.l_min", "must be below display.l_max = " + FormatConfigValue(l_max));
  if (luminance == "gamma")
    p.luminance = LuminanceResponse::Gamma(c.GetFloat("display.gamma"), l_min, l_max);
  if (luminance == "gsdf") {
    if (l_min < 0.05 || l_max > 4000)
      c.Fail(l_min < 0.05 ? "display.l_min" : "display.l_max",
             "the GSDF covers 0.05 to 4000 cd/m^2");
    p.luminance = LuminanceResponse::Gsdf(l_min, l_max);
  }

  const std::string& technology = c.GetString("display.technology");
  p.technology = technology == "passive"  ? Technology::kPassive
                 : technology == "active" ? Technology::kActive
                                          : Technology::kNone;
  if (profile && profile->technology) p.technology = *profile->technology;
  p.passive_fill =
      c.GetString("display.passive_fill") == "repeat" ? PassiveFill::kRepeat : PassiveFill::kBlack;
  p.duty = profile && profile->duty ? *profile->duty : c.GetFloat("display.duty");
  p.noise_stddev = profile && profile->noise_stddev ? *profile->noise_stddev
                                                    : c.GetFloat("display.noise_stddev");
  p.profile = std::move(profile);
  return DisplayModel(std::move(p), seed);
}

double DisplayPixelPitch(const Config& c) {
  if (const std::string& name = c.GetString("display.profile"); !name.empty()) {
    const DisplayProfile profile = ReadDisplayProfile(name);
    if (profile.pixel_pitch) return *profile.pixel_pitch;
  }
  return c.GetFloat("display.pixel_pitch");
}

}  // namespace stereobs::display
