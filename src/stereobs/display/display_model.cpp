#include "stereobs/display/display_model.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "stereobs/core/check.h"
#include "stereobs/core/parallel.h"
#include "stereobs/core/random.h"
#include "stereobs/io/stereo_images.h"

namespace stereobs::display {

void ApplyCrosstalk(render::StereoPair& pair, double beta_left, double beta_right, double black) {
  STEREOBS_CHECK(pair.left.width() == pair.right.width() &&
                 pair.left.height() == pair.right.height());
  const auto bl = static_cast<float>(beta_left), br = static_cast<float>(beta_right),
             k = static_cast<float>(black);
  float* l = pair.left.data();
  float* r = pair.right.data();
  for (int64_t n = 0; n < pair.left.size(); ++n) {
    const float gl = l[n], gr = r[n];
    l[n] = gl + ConstantLeakage(bl, gr, k);
    r[n] = gr + ConstantLeakage(br, gl, k);
  }
}

void QuantizeToBits(Image<float>& image, int bits) {
  STEREOBS_CHECK(bits >= 1 && bits <= 16);
  const double levels = std::ldexp(1.0, bits) - 1;
  float* p = image.data();
  for (int64_t n = 0; n < image.size(); ++n) {
    const double x = std::clamp(static_cast<double>(p[n]), 0.0, 1.0);
    // Round to nearest, halves up, as QuantizeGray does for voxels.
    p[n] = static_cast<float>(std::floor(x * levels + 0.5) / levels);
  }
}

void ApplyLuminance(Image<float>& image, const LuminanceResponse& response) {
  float* p = image.data();
  for (int64_t n = 0; n < image.size(); ++n) p[n] = static_cast<float>(response(p[n]));
}

void ApplyPassive(render::StereoPair& pair, PassiveFill fill, float black_left, float black_right) {
  const int64_t row0 = pair.left.y0();
  for (auto [image, kept] : {std::pair{&pair.left, 0}, std::pair{&pair.right, 1}}) {
    const float black = kept == 0 ? black_left : black_right;
    for (int64_t y = 0; y < image->height(); ++y) {
      if ((row0 + y) % 2 == kept) continue;
      // Row y belongs to the other eye: dark, or a copy of this eye's neighbouring row.
      const int64_t source = kept == 0 ? y - 1 : std::min(y + 1, image->height() - 1);
      for (int64_t x = 0; x < image->width(); ++x) {
        const bool has_source = source >= 0 && (row0 + source) % 2 == kept;
        (*image)(x, y) = fill == PassiveFill::kRepeat && has_source ? (*image)(x, source) : black;
      }
    }
  }
}

int64_t ApplyProfileLuminance(render::StereoPair& pair, const DisplayProfile& p) {
  STEREOBS_CHECK(pair.left.width() == pair.right.width() &&
                 pair.left.height() == pair.right.height());
  const LuminanceResponse &rl = p.luminance[0], &rr = p.luminance[1];
  // The other eye's black, as the constant model's leakage counts light above it.
  const auto kl = static_cast<float>(rl.black()), kr = static_cast<float>(rr.black());
  const int64_t w = pair.left.width(), rows = pair.left.frame_height();
  int64_t clamped = 0;
  // No light is negative: the screen's own luminance is at least zero (a compare, so that a
  // value of -0 stays as it was).
  auto light = [&clamped](float v) {
    if (v < 0) {
      ++clamped;
      return 0.0f;
    }
    return v;
  };
  for (int64_t y = 0; y < pair.left.height(); ++y) {
    const double fraction =
        rows > 1 ? static_cast<double>(pair.left.y0() + y) / static_cast<double>(rows - 1) : 0.0;
    const auto sl = static_cast<float>(p.RowScale(0, fraction)),
               sr = static_cast<float>(p.RowScale(1, fraction));
    const auto bl = static_cast<float>(p.beta[0]) * sl, br = static_cast<float>(p.beta[1]) * sr;
    for (int64_t x = 0; x < w; ++x) {
      const float gl = pair.left(x, y), gr = pair.right(x, y);
      const auto ll = static_cast<float>(rl(gl)), lr = static_cast<float>(rr(gr));
      if (p.table) {
        pair.left(x, y) = light(ll + sl * static_cast<float>((*p.table)[0](gl, gr)));
        pair.right(x, y) = light(lr + sr * static_cast<float>((*p.table)[1](gr, gl)));
      } else {
        pair.left(x, y) = light(ll + ConstantLeakage(bl, lr, kr));
        pair.right(x, y) = light(lr + ConstantLeakage(br, ll, kl));
      }
    }
  }
  return clamped;
}

void ApplyActive(render::StereoPair& pair, double duty) {
  const auto d = static_cast<float>(duty);
  for (Image<float>* image : {&pair.left, &pair.right}) {
    float* p = image->data();
    for (int64_t n = 0; n < image->size(); ++n) p[n] *= d;
  }
}

void AddDisplayNoise(render::StereoPair& pair, double noise_stddev, uint64_t seed,
                     const object::ImageKey& key) {
  const RandomStream stream{seed, Stream::kDisplayNoise, static_cast<uint32_t>(key.hypothesis),
                            key.index};
  const int64_t w = pair.left.width(), h = pair.left.height();
  const int64_t x0 = pair.left.x0(), y0 = pair.left.y0(), frame_width = pair.left.frame_width();
  ParallelFor(0, h, [&](int64_t y) {
    for (int64_t x = 0; x < w; ++x) {
      const auto pixel = static_cast<uint64_t>(x0 + x + frame_width * (y0 + y));
      pair.left(x, y) += static_cast<float>(noise_stddev * stream.NormalAt(2 * pixel));
      pair.right(x, y) += static_cast<float>(noise_stddev * stream.NormalAt(2 * pixel + 1));
    }
  });
}

DisplayModel::DisplayModel(DisplayParams params, uint64_t seed)
    : params_(std::move(params)), seed_(seed) {
  STEREOBS_CHECK(params_.crosstalk_left >= 0 && params_.crosstalk_left <= 1);
  STEREOBS_CHECK(params_.crosstalk_right >= 0 && params_.crosstalk_right <= 1);
  STEREOBS_CHECK(params_.bits == 0 || (params_.bits >= 1 && params_.bits <= 16));
}

bool DisplayModel::IsIdentity() const {
  const DisplayParams& p = params_;
  return p.crosstalk_left == 0 && p.crosstalk_right == 0 && p.bits == 0 && !p.luminance &&
         !p.profile && p.technology == Technology::kNone && p.noise_stddev == 0;
}

io::PngScale DisplayModel::PngScaleOf(const render::StereoPair& shown) const {
  if (params_.luminance || params_.profile) return io::OwnRange(shown.left, shown.right);
  return {};
}

float DisplayModel::Black(int eye) const {
  const DisplayParams& p = params_;
  if (p.profile) {
    const auto e = static_cast<size_t>(eye);
    return static_cast<float>(p.profile->luminance[e].black() + p.profile->ambient);
  }
  return p.luminance ? static_cast<float>(p.luminance->black()) : 0.0f;
}

render::StereoPair DisplayModel::Apply(const render::StereoPair& rendered,
                                       const object::ImageKey& key, int64_t* clamped) const {
  render::StereoPair pair = rendered;
  if (IsIdentity()) return pair;
  const DisplayParams& p = params_;
  const bool crosstalk = p.crosstalk_left != 0 || p.crosstalk_right != 0;
  if (crosstalk && !p.luminance && !p.profile)
    ApplyCrosstalk(pair, p.crosstalk_left, p.crosstalk_right);
  if (p.bits > 0) {
    QuantizeToBits(pair.left, p.bits);
    QuantizeToBits(pair.right, p.bits);
  }
  if (p.profile) {
    const int64_t below_zero = ApplyProfileLuminance(pair, *p.profile);
    if (clamped) *clamped += below_zero;
    if (p.profile->ambient != 0) {
      const auto a = static_cast<float>(p.profile->ambient);
      for (Image<float>* image : {&pair.left, &pair.right})
        for (int64_t n = 0; n < image->size(); ++n) image->data()[n] += a;
    }
  } else if (p.luminance) {
    ApplyLuminance(pair.left, *p.luminance);
    ApplyLuminance(pair.right, *p.luminance);
    // Light from the other eye's image adds above the display's black level.
    if (crosstalk)
      ApplyCrosstalk(pair, p.crosstalk_left, p.crosstalk_right,
                     static_cast<float>(p.luminance->black()));
  }
  if (p.technology == Technology::kPassive) ApplyPassive(pair, p.passive_fill, Black(0), Black(1));
  if (p.technology == Technology::kActive) ApplyActive(pair, p.duty);
  if (p.profile)
    for (int e = 0; e < 2; ++e)
      if (const double t = p.profile->transmission[static_cast<size_t>(e)]; t != 1) {
        Image<float>& image = e == 0 ? pair.left : pair.right;
        for (int64_t n = 0; n < image.size(); ++n) image.data()[n] *= static_cast<float>(t);
      }
  if (p.noise_stddev > 0) AddDisplayNoise(pair, p.noise_stddev, seed_, key);
  return pair;
}

std::string DisplayModel::Describe() const {
  if (IsIdentity()) return "identity";
  const DisplayParams& p = params_;
  std::ostringstream os;
  const char* sep = "";
  auto next = [&]() -> std::ostream& {
    os << sep;
    sep = ", ";
    return os;
  };
  if (p.profile) next() << "profile '" << p.profile->name << "'";
  if (p.crosstalk_left != 0 || p.crosstalk_right != 0)
    next() << "crosstalk " << p.crosstalk_left << "/" << p.crosstalk_right
           << (p.luminance ? " in luminance" : " in gray levels");
  if (p.bits > 0) next() << p.bits << " bits";
  if (p.luminance)
    next() << "luminance " << p.luminance->black() << "-" << p.luminance->white() << " cd/m^2";
  if (p.technology == Technology::kPassive)
    next() << "passive (" << (p.passive_fill == PassiveFill::kBlack ? "black" : "repeated")
           << " rows)";
  if (p.technology == Technology::kActive) next() << "active (duty " << p.duty << ")";
  if (p.noise_stddev > 0) next() << "noise " << p.noise_stddev;
  return os.str();
}

}  // namespace stereobs::display
