// The display operator S_v (eq 2): from the rendered pair (g_l, g_r) to what each eye receives
// (L_l, L_r). A chain of steps, each off unless configured, applied in this order:
//   1. crosstalk (eq 3-4)     L_l = g_l + beta_l g_r,  L_r = g_r + beta_r g_l
//   2. gray-level range       clip to [0, 1] and quantize to 2^bits - 1 levels
//   3. luminance              gamma or DICOM GSDF between Lmin and Lmax (cd/m^2); with it on,
//                             crosstalk acts in luminance: L_l = L(g_l) + beta_l (L(g_r) - L(0))
//   4. technology             passive (row-interleaved) or active (time-sequential, duty factor)
//   5. display noise          Gaussian per pixel and frame
// Images are the renderer's values C in [0, 1] (the display's normalized gray level, G / (2^bits
// - 1)) until the luminance step, then cd/m^2. With no step on, the chain is the identity and
// returns its input bit for bit (the paper's setting). See docs/display.md.
//
//   DisplayModel display(params, seed);
//   render::StereoPair shown = display.Apply(rendered, key);
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "stereobs/display/luminance.h"
#include "stereobs/display/profile.h"
#include "stereobs/io/stereo_images.h"
#include "stereobs/object/image_key.h"
#include "stereobs/render/ray_caster.h"

namespace stereobs::display {

enum class PassiveFill {
  kBlack,   // the other eye's rows are dark for this eye (what the polarizer does)
  kRepeat,  // each of this eye's rows shown twice (line doubling)
};

struct DisplayParams {
  double crosstalk_left = 0;   // beta_l: fraction of the right image reaching the left eye
  double crosstalk_right = 0;  // beta_r: fraction of the left image reaching the right eye
  int bits = 0;                // 0: no clipping or quantization; else 8, 10 or 12
  std::optional<LuminanceResponse> luminance;  // none: stay in gray levels
  Technology technology = Technology::kNone;
  PassiveFill passive_fill = PassiveFill::kBlack;
  double duty = 0.5;        // active: fraction of the time each eye's shutter is open
  double noise_stddev = 0;  // in the output's units (gray level fraction, or cd/m^2)
  // A measured display (display/profile.h): its luminance, crosstalk, ambient light and glasses
  // replace the crosstalk and luminance above.
  std::optional<DisplayProfile> profile;
};

class DisplayModel {
 public:
  DisplayModel(DisplayParams params, uint64_t seed);

  bool IsIdentity() const;
  // The images may be windows of the frame (Image::PlaceIn): passive rows go by the frame's row
  // parity and display noise by the frame's pixel, so a window shows what the whole frame does.
  // A measured profile's luminance below zero (a negative crosstalk larger than the light it
  // subtracts from) is clamped to 0 cd/m^2, as light is; `clamped` (when given) gains the number
  // of pixels, both eyes together, that were.
  render::StereoPair Apply(const render::StereoPair& rendered, const object::ImageKey& key,
                           int64_t* clamped = nullptr) const;
  const DisplayParams& params() const { return params_; }
  // "identity", or the active steps: "crosstalk 0.05/0.05, 8 bits, GSDF 0.5-350 cd/m^2, ..."
  std::string Describe() const;
  // The units of the displayed images: "cd/m^2" with a luminance model, otherwise
  // "gray level fraction" (0 black, 1 the top gray level).
  const char* Units() const {
    return params_.luminance || params_.profile ? "cd/m^2" : "gray level fraction";
  }
  // How PNGs of its output map values to gray: luminance over the pair's own range onto
  // [0, 255], or gray level fractions as they are (scale 1, offset 0).
  io::PngScale PngScaleOf(const render::StereoPair& shown) const;
  // Black: what each eye sees of gray level 0 with no crosstalk, in the output's units.
  float Black(int eye) const;

 private:
  DisplayParams params_;
  uint64_t seed_;
};

// The steps, for use on their own and in tests.
void ApplyCrosstalk(render::StereoPair& pair, double beta_left, double beta_right,
                    double black = 0);
void QuantizeToBits(Image<float>& image, int bits);
void ApplyLuminance(Image<float>& image, const LuminanceResponse& response);
// Passive: the left eye keeps the frame's rows 0, 2, 4, ...; the right eye rows 1, 3, 5, ...
void ApplyPassive(render::StereoPair& pair, PassiveFill fill, float black_left, float black_right);
// A profile's luminance and crosstalk (L_e = R_e(g_e) + s_e(y) X_e(g_e, g_o)), from gray levels
// to cd/m^2; with one constant beta per eye and no row scale it is ApplyLuminance then
// ApplyCrosstalk in luminance, bit for bit. Luminance below zero is clamped to zero; returns how
// many pixels (both eyes) were.
int64_t ApplyProfileLuminance(render::StereoPair& pair, const DisplayProfile& profile);
void ApplyActive(render::StereoPair& pair, double duty);
// Adds noise_stddev z per pixel from the image's display-noise stream: left pixel (x, y) of the
// full frame takes normal draw 2 (x + W y), right pixel draw 2 (x + W y) + 1, W the frame width.
void AddDisplayNoise(render::StereoPair& pair, double noise_stddev, uint64_t seed,
                     const object::ImageKey& key);

}  // namespace stereobs::display
